// Sizes of wasm files: raw, gzip -9 and brotli (quality 11), as JSON lines.
// Usage: node bench/wasm_size.mjs NAME=FILE.wasm ...
import { readFileSync } from 'node:fs';
import { brotliCompressSync, constants, gzipSync } from 'node:zlib';

for (const argument of process.argv.slice(2)) {
  const [name, file] = argument.split('=');
  const bytes = readFileSync(file);
  console.log(JSON.stringify({
    name,
    raw_bytes: bytes.length,
    gzip_bytes: gzipSync(bytes, { level: 9 }).length,
    brotli_bytes: brotliCompressSync(bytes, { params: { [constants.BROTLI_PARAM_QUALITY]: 11 } }).length,
  }));
}
