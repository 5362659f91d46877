//! The web app's diagnosis worker, a Web Worker with its own wasm (Trunk builds it beside the
//! app, web/index.html): it takes a diagnosis's job as bytes (a baseline's, a candidate's or a
//! prediction-error fit), does it and answers with the outcome as bytes
//! ([`pendulab::identify::diagnose::DiagnosisJob`]); the app's
//! `app::workers` hands the jobs out. It says "ready" once it listens (a message sent before
//! would be lost while its wasm loads), and answers a message it cannot read with text, the
//! reason, so that the app does that work itself.

#[cfg(target_arch = "wasm32")]
fn main() {
    use js_sys::Uint8Array;
    use pendulab::identify::diagnose::DiagnosisJob;
    use wasm_bindgen::prelude::{Closure, JsValue};
    use wasm_bindgen::JsCast as _;
    use web_sys::{DedicatedWorkerGlobalScope, MessageEvent};

    let scope: DedicatedWorkerGlobalScope = js_sys::global().unchecked_into();
    let reply_to = scope.clone();
    let on_message = Closure::<dyn Fn(MessageEvent)>::new(move |event: MessageEvent| {
        let data = event.data();
        let answer: JsValue = if data.is_instance_of::<Uint8Array>() {
            let job = Uint8Array::new(&data).to_vec();
            match DiagnosisJob::from_bytes(&job).and_then(|job| job.run().to_bytes()) {
                Ok(outcome) => Uint8Array::from(outcome.as_slice()).into(),
                Err(error) => JsValue::from_str(&error.to_string()),
            }
        } else {
            JsValue::from_str("a message that is not a diagnosis's job")
        };
        // The page is gone if this fails; nothing is left to tell.
        let _ = reply_to.post_message(&answer);
    });
    scope.set_onmessage(Some(on_message.as_ref().unchecked_ref()));
    // Listens for the worker's life.
    on_message.forget();
    let _ = scope.post_message(&JsValue::from_str("ready"));
}

#[cfg(not(target_arch = "wasm32"))]
fn main() {
    eprintln!(
        "pendulab-worker is the web app's diagnosis worker and runs only in a browser; \
         natively the diagnosis fits its candidates on threads"
    );
    std::process::exit(2);
}
