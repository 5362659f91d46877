//! Files in and out: configurations, links, traces, PNGs, and the saved configuration.

use super::support::*;

#[test]
fn a_saved_configuration_loads_back_and_a_bad_one_changes_nothing() {
    let mut harness = harness();
    let mut params = Params::default();
    params.controller.pid.kp_v_per_rad = 23.5;
    let json = serde_json::to_string_pretty(&params).expect("json");
    harness
        .state()
        .inbox
        .push("mine.json".into(), Ok(json.into_bytes()));
    harness.run_steps(2);
    assert_eq!(
        harness.state().state.params().controller.pid.kp_v_per_rad,
        23.5
    );
    harness.state().inbox.push(
        "broken.json".into(),
        Ok(b"{\"controller\": {\"pid\": 7}}".to_vec()),
    );
    harness.run_steps(2);
    let message = harness.state().state.message().unwrap_or_default();
    assert!(message.contains("broken.json"), "{message}");
    assert_eq!(
        harness.state().state.params().controller.pid.kp_v_per_rad,
        23.5
    );
}

#[test]
fn the_share_link_carries_the_whole_configuration() {
    let mut params = Params::default();
    params.stick.length_m = 0.6;
    params.effects.backlash.enabled = true;
    let query = pendulab::app::files::share_query(&params).expect("a link");
    let encoded = query.strip_prefix("?params=").expect("the query");
    assert!(!encoded.contains(['{', '"', ' ', '&', '#']), "{encoded}");
    let json = percent_encoding::percent_decode_str(encoded)
        .decode_utf8()
        .expect("utf-8");
    assert_eq!(Params::from_json(&json).expect("params"), params);
}

#[test]
fn an_exported_trace_is_a_measurement_file() {
    let mut app = PendulabApp::with_params(Params::default());
    for _ in 0..30 {
        app.state.advance(0.1); // frames are capped; 3 s in 0.1 s frames
    }
    let trace: Vec<_> = app.state.trace().iter().cloned().collect();
    assert!(trace.len() > 250, "{}", trace.len());
    let mut text = Vec::new();
    pendulab::measurement::trace_csv(&mut text, app.state.params(), &trace).expect("csv");
    let record = pendulab::measurement::Record::from_csv(&String::from_utf8(text).expect("utf-8"))
        .expect("a measurement file");
    assert_eq!(record.len(), trace.len());
    assert_eq!(record.stick_length_m, 1.0);
}

#[test]
fn the_window_is_saved_as_png_when_its_screenshot_arrives() {
    use pendulab::app::files::SaveTarget;
    let folder = scratch_folder("png");
    let mut harness = harness();
    harness.state_mut().save_target = SaveTarget::Folder(folder.clone());
    harness.get_by_label("File").click();
    harness.run_steps(2);
    harness.get_by_label("Save window (PNG)").click();
    harness.run_steps(2);
    // The test harness paints nothing, so the screenshot eframe would deliver is made here:
    // the window's size at one pixel per point, a known colour.
    let shots = harness.state().shots.clone();
    assert_eq!(shots.pending(), 1, "the button asks for one screenshot");
    let image = egui::ColorImage::new(
        [1400, 900],
        vec![egui::Color32::from_rgb(12, 34, 56); 1400 * 900],
    );
    shots.arrive(0, std::sync::Arc::new(image));
    harness.run_steps(2);
    let path = folder.join("pendulab-window.png");
    let message = harness.state().state.message().unwrap_or_default();
    assert!(message.contains("pendulab-window.png"), "{message}");
    let bytes = std::fs::read(&path).expect("the PNG was written");
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().expect("a PNG");
    let mut pixels = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut pixels).expect("a frame");
    assert_eq!((info.width, info.height), (1400, 900));
    assert_eq!(&pixels[..4], &[12, 34, 56, 255]);
    let _ = std::fs::remove_dir_all(&folder);
}

#[test]
fn saving_the_configuration_writes_json_that_loads_back() {
    use pendulab::app::files::SaveTarget;
    let folder = scratch_folder("config");
    let mut harness = harness();
    harness.state_mut().save_target = SaveTarget::Folder(folder.clone());
    harness
        .state_mut()
        .state
        .apply(pendulab::app::AppCommand::SetParams(Box::new({
            let mut params = Params::default();
            params.stick.length_m = 0.45;
            params
        })));
    harness.get_by_label("File").click();
    harness.run_steps(2);
    harness.get_by_label("Save configuration (JSON)").click();
    harness.run_steps(2);
    let text = std::fs::read_to_string(folder.join("pendulab-config.json")).expect("written");
    assert_eq!(
        Params::from_json(&text).expect("loads").stick.length_m,
        0.45
    );
    let _ = std::fs::remove_dir_all(&folder);
}

#[test]
fn the_configuration_is_kept_across_reloads_and_old_or_broken_saves_are_handled() {
    use pendulab::app::{save_params, saved_params};
    let mut storage = MemoryStorage::default();
    assert_eq!(saved_params(&storage), None);
    let mut params = Params::default();
    params.stick.length_m = 0.5;
    params.controller.pid.kp_v_per_rad = 31.0;
    save_params(&mut storage, &params).expect("the configuration serializes");
    assert_eq!(saved_params(&storage), Some(params));
    // An older save without the fields added since: they take their defaults.
    storage.0.insert(
        "pendulab-params".into(),
        r#"{"stick": {"length_m": 0.7}}"#.into(),
    );
    let old = saved_params(&storage).expect("an old save loads");
    assert_eq!(old.stick.length_m, 0.7);
    assert_eq!(old.motor, Params::default().motor);
    // A broken or impossible save is ignored (the app starts from the defaults), never a panic.
    for broken in ["{\"stick\": ", "not json", r#"{"stick": {"length_m": -1}}"#] {
        storage.0.insert("pendulab-params".into(), broken.into());
        assert_eq!(saved_params(&storage), None, "{broken}");
    }
}
