//! Files in and out of the app: in the browser a download and the page's file picker,
//! natively the system's file dialogs (rfd: the XDG desktop portal on Linux), or a fixed
//! folder; the inbox where dropped and picked files arrive ([`FileInbox`]); and the
//! shareable link of a configuration.

use std::cell::RefCell;
use std::rc::Rc;

use crate::params::Params;

/// The bundled real run: the ENME403 lab cart's closed loop of 2019-05-08 (the test copy, with
/// the reference and gains its README states), read on the built-in `enme403` rig. Natively
/// it is part of the program; the web build fetches it ([`REAL_RUN_URL`]), which keeps its
/// megabyte out of the wasm the page loads first.
#[cfg(not(target_arch = "wasm32"))]
pub const REAL_RUN_CSV: &str = include_str!("../../tests/data/ucant_pend_set1.csv");

/// Where the web build serves the bundled real run: beside the page (Trunk copies it,
/// `web/index.html`).
pub const REAL_RUN_URL: &str = "ucant_pend_set1.csv";

/// The name the bundled real run arrives under in the [`FileInbox`]: the app loads it as the
/// real run, on its rig.
pub const REAL_RUN_FILE: &str = "ucant_pend_set1.csv (the bundled real run)";

/// Puts the bundled real run into `inbox`: at once natively, when the browser has fetched it
/// in the web build.
#[cfg(not(target_arch = "wasm32"))]
pub fn fetch_real_run(inbox: &FileInbox, _ctx: &egui::Context) {
    inbox.push(REAL_RUN_FILE.into(), Ok(REAL_RUN_CSV.as_bytes().to_vec()));
}

/// Puts the bundled real run into `inbox`: at once natively, when the browser has fetched it
/// in the web build.
#[cfg(target_arch = "wasm32")]
pub fn fetch_real_run(inbox: &FileInbox, ctx: &egui::Context) {
    let inbox = inbox.clone();
    let ctx = ctx.clone();
    wasm_bindgen_futures::spawn_local(async move {
        let text = fetch_text(REAL_RUN_URL).await;
        inbox.push(REAL_RUN_FILE.into(), text.map(String::into_bytes));
        ctx.request_repaint();
    });
}

/// The text at `url`, fetched by the browser; an error in words.
#[cfg(target_arch = "wasm32")]
async fn fetch_text(url: &str) -> Result<String, String> {
    use wasm_bindgen::JsCast as _;
    use wasm_bindgen_futures::JsFuture;
    let fail = |what: &str| format!("{url} could not be fetched: {what}");
    let window = web_sys::window().ok_or_else(|| fail("no window"))?;
    let response = JsFuture::from(window.fetch_with_str(url))
        .await
        .map_err(|_| fail("no connection"))?
        .dyn_into::<web_sys::Response>()
        .map_err(|_| fail("no response"))?;
    if !response.ok() {
        return Err(fail(&format!("HTTP {}", response.status())));
    }
    let text = response.text().map_err(|_| fail("no body"))?;
    JsFuture::from(text)
        .await
        .ok()
        .and_then(|value| value.as_string())
        .ok_or_else(|| fail("the body is not text"))
}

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

/// Files that arrived (dropped on the window, or picked in the browser), read or failed.
/// Natively a dropped file is read at once; in the browser reading is asynchronous, so the
/// file lands here when the browser has read it.
#[derive(Clone, Default)]
pub struct FileInbox(Rc<RefCell<Vec<ArrivedFile>>>);

/// A file's name and its bytes, or why they could not be read.
type ArrivedFile = (String, Result<Vec<u8>, String>);

impl FileInbox {
    /// Takes the files dropped on the window this frame.
    pub fn receive_dropped(&self, ui: &egui::Ui) {
        let dropped = ui.input(|i| i.raw.dropped_files.clone());
        for file in dropped {
            let path = file.path();
            let name = path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| path.display().to_string());
            #[cfg(not(target_arch = "wasm32"))]
            self.0.borrow_mut().push((name, file.bytes()));
            #[cfg(target_arch = "wasm32")]
            {
                let inbox = self.clone();
                let ctx = ui.ctx().clone();
                wasm_bindgen_futures::spawn_local(async move {
                    let bytes = file.bytes_async().await;
                    inbox.0.borrow_mut().push((name, bytes));
                    ctx.request_repaint();
                });
            }
        }
    }

    /// Puts a file in (the browser's file picker does).
    pub fn push(&self, name: String, bytes: Result<Vec<u8>, String>) {
        self.0.borrow_mut().push((name, bytes));
    }

    /// The files that arrived, as (name, text); a file that could not be read or is not text
    /// becomes a message.
    pub fn take(&self) -> Vec<Result<(String, String), String>> {
        self.0
            .borrow_mut()
            .drain(..)
            .map(|(name, bytes)| {
                let bytes = bytes.map_err(|e| format!("{name} could not be read: {e}"))?;
                let text = String::from_utf8(bytes)
                    .map_err(|_| format!("{name} is not a text (CSV or JSON) file"))?;
                Ok((name, text))
            })
            .collect()
    }
}

/// Opens the system's file dialog; the chosen file arrives in `inbox`. (It blocks the frame
/// while the dialog is open, as a modal dialog does.)
#[cfg(not(target_arch = "wasm32"))]
pub fn pick_file(inbox: &FileInbox, _ctx: &egui::Context) {
    if let Some((name, bytes)) = open_file_dialog() {
        inbox.push(name, bytes);
    }
}

/// Opens the browser's file picker; the chosen file arrives in `inbox`.
#[cfg(target_arch = "wasm32")]
pub fn pick_file(inbox: &FileInbox, ctx: &egui::Context) {
    use wasm_bindgen::JsCast as _;
    let Some(document) = web_sys::window().and_then(|w| w.document()) else {
        return;
    };
    let Ok(input) = document
        .create_element("input")
        .map(|e| e.unchecked_into::<web_sys::HtmlInputElement>())
    else {
        return;
    };
    input.set_type("file");
    input.set_accept(".csv,.json,.rig,text/csv,text/plain,application/json");
    let inbox = inbox.clone();
    let ctx = ctx.clone();
    let picked = input.clone();
    let on_change = wasm_bindgen::closure::Closure::once_into_js(move || {
        let Some(file) = picked.files().and_then(|files| files.get(0)) else {
            return;
        };
        let name = file.name();
        wasm_bindgen_futures::spawn_local(async move {
            let text = wasm_bindgen_futures::JsFuture::from(file.text()).await;
            let bytes = text
                .ok()
                .and_then(|value| value.as_string())
                .map(String::into_bytes)
                .ok_or_else(|| "the browser could not read it".to_string());
            inbox.push(name, bytes);
            ctx.request_repaint();
        });
    });
    input.set_onchange(Some(on_change.unchecked_ref()));
    input.click();
}
