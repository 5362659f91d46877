//! Files out of the app: a download in the browser, a file in the working directory natively
//! (the desktop app has no file dialog yet), and the shareable link of a configuration.

use crate::params::Params;

/// Offers `bytes` as a file called `name`. Returns what happened, in words, for the status
/// line.
pub fn save_file(name: &str, mime: &str, bytes: &[u8]) -> Result<String, String> {
    #[cfg(target_arch = "wasm32")]
    {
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
        let _ = mime;
        let path = std::env::current_dir()
            .map_err(|e| e.to_string())?
            .join(name);
        std::fs::write(&path, bytes).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(format!("wrote {}", path.display()))
    }
}

/// The query that opens the app with `params`: `?params=` and the URL-encoded JSON (the
/// link the web build's start reads back).
pub fn share_query(params: &Params) -> String {
    let json = serde_json::to_string(params).unwrap_or_default();
    let encoded = percent_encoding::utf8_percent_encode(&json, percent_encoding::NON_ALPHANUMERIC);
    format!("?params={encoded}")
}
