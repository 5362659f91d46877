//! Files in and out of the app: in the browser a download and the page's file picker,
//! natively the system's file dialogs (rfd: the XDG desktop portal on Linux), or a fixed
//! folder; and the shareable link of a configuration.

use crate::params::Params;

/// Where the desktop app puts the files it saves (the browser always offers a download).
#[derive(Clone, Debug, Default, PartialEq)]
pub enum SaveTarget {
    /// Ask with the system's save dialog.
    #[default]
    Dialog,
    /// Write into this folder without asking (tests, scripted sessions).
    Folder(std::path::PathBuf),
}

/// Offers `bytes` as a file called `name`. Returns what happened, in words, for the status
/// line.
pub fn save_file(
    target: &SaveTarget,
    name: &str,
    mime: &str,
    bytes: &[u8],
) -> Result<String, String> {
    #[cfg(target_arch = "wasm32")]
    {
        let _ = target;
        use wasm_bindgen::JsCast as _;
        let fail = |what: &str| format!("{name} could not be offered: {what}");
        let document = web_sys::window()
            .and_then(|w| w.document())
            .ok_or_else(|| fail("no document"))?;
        let parts = js_sys::Array::new();
        parts.push(&js_sys::Uint8Array::from(bytes).buffer());
        let options = web_sys::BlobPropertyBag::new();
        options.set_type(mime);
        let blob = web_sys::Blob::new_with_buffer_source_sequence_and_options(&parts, &options)
            .map_err(|_| fail("the browser refused the data"))?;
        let url =
            web_sys::Url::create_object_url_with_blob(&blob).map_err(|_| fail("no object URL"))?;
        let anchor = document
            .create_element("a")
            .map_err(|_| fail("no link element"))?
            .unchecked_into::<web_sys::HtmlAnchorElement>();
        anchor.set_href(&url);
        anchor.set_download(name);
        anchor.click();
        let _ = web_sys::Url::revoke_object_url(&url);
        Ok(format!("downloaded {name}"))
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        let path = match target {
            SaveTarget::Folder(folder) => folder.join(name),
            SaveTarget::Dialog => {
                let extension = name.rsplit_once('.').map_or("", |(_, e)| e);
                let chosen = rfd::FileDialog::new()
                    .set_file_name(name)
                    .add_filter(mime, &[extension])
                    .save_file();
                match chosen {
                    Some(path) => path,
                    None => return Ok(format!("{name} not saved (no file chosen)")),
                }
            }
        };
        std::fs::write(&path, bytes).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(format!("wrote {}", path.display()))
    }
}

/// Natively: asks for a measurement file or a configuration with the system's open dialog and
/// reads it. `None` when no file was chosen; a file over the measurement size limit is refused
/// before it is read.
#[cfg(not(target_arch = "wasm32"))]
pub fn open_file_dialog() -> Option<(String, Result<Vec<u8>, String>)> {
    let path = rfd::FileDialog::new()
        .add_filter(
            "measurement, configuration or rig",
            &["csv", "txt", "json", "rig"],
        )
        .add_filter("any file", &["*"])
        .pick_file()?;
    let name = path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let limit = crate::measurement::MAX_FILE_BYTES;
    let bytes = match std::fs::metadata(&path) {
        Ok(meta) if meta.len() > limit as u64 => Err(format!(
            "the file is {} bytes, over the limit of {limit} bytes",
            meta.len()
        )),
        Ok(_) => std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display())),
        Err(e) => Err(format!("{}: {e}", path.display())),
    };
    Some((name, bytes))
}

/// The query that opens the app with `params`: `?params=` and the URL-encoded JSON (the
/// link the web build's start reads back). An error in words when they do not serialize.
pub fn share_query(params: &Params) -> Result<String, String> {
    let json = serde_json::to_string(params).map_err(|e| format!("no link made: {e}"))?;
    let encoded = percent_encoding::utf8_percent_encode(&json, percent_encoding::NON_ALPHANUMERIC);
    Ok(format!("?params={encoded}"))
}
