"""The largest parts of a wasm file by crate, from twiggy's item list.

Usage: twiggy top -n 1000000 -f csv FILE.wasm | python3 bench/wasm_parts.py [N]

An item is counted under the first path segment of its name (`egui::...` under egui, a trait
impl `<vello_cpu::... as ...>` under vello_cpu); sections and data segments under their own
names. Shallow sizes, before wasm-bindgen and wasm-opt (which keep the proportions roughly, and
strip the names).
"""

import csv
import re
import sys
from collections import Counter


def owner(name):
    if name.startswith(("data segment", "custom section", '"function names"', "table", "elem", "type", "import", "export")):
        return name
    name = name.lstrip("<&*")
    for prefix in ("core::ptr::drop_in_place<", "dyn "):
        if name.startswith(prefix):
            name = name[len(prefix):].lstrip("<&*")
    match = re.match(r"([A-Za-z_][A-Za-z0-9_]*)::", name)
    return match.group(1) if match else "(unnamed)"


def main():
    top = int(sys.argv[1]) if len(sys.argv) > 1 else 15
    sizes = Counter()
    total = 0
    for row in csv.DictReader(sys.stdin):
        size = int(row["ShallowSize"])
        sizes[owner(row["Name"])] += size
        total += size
    print(f"{'part':<40} {'bytes':>10} {'share':>7}")
    for name, size in sizes.most_common(top):
        print(f"{name[:40]:<40} {size:>10} {100 * size / total:>6.1f}%")
    print(f"{'total':<40} {total:>10}")


if __name__ == "__main__":
    main()
