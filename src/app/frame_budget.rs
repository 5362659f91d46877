//! How much of a frame the workspace's pending work (a fit, a diagnosis, the fit-by-horizon
//! curve) gets: the least budget where the display sets the pace, more where the frame would
//! otherwise idle.

/// Time a frame gives a running fit or diagnosis at least, s, in steps of a fixed amount of
/// work (`STEP_SAMPLE_RUNS`). With the drawing (about 7 ms in the browser) a frame's update stays
/// near 15 ms: in headless Chromium at 640 x 400, where the renderer itself keeps 60 fps, a
/// diagnosis runs at a median frame interval of 16.7 ms with the longest update 22 to 26 ms
/// (at 15 ms: 33 ms and 37 ms), and it is no slower, 13 to 14 s against 15.6 s, since the
/// frames come faster. BENCHMARKS.md, "In the browser while it diagnoses".
pub const FRAME_BUDGET_SECS: f64 = 0.008;

/// The most time a frame gives pending work, s: with the drawing, a frame's update stays well
/// under 50 ms, so the workspace still answers the pointer at 20 frames a second or more.
pub const MAX_FRAME_BUDGET_SECS: f64 = 0.024;

/// The share of the previous frame's idle time (its interval less the app's CPU time) that the
/// next frame adds to [`FRAME_BUDGET_SECS`].
pub const IDLE_SHARE: f64 = 0.5;

/// The time this frame gives pending work, s, from the previous frame: its interval, the
/// app's CPU time in it (eframe's `cpu_usage`; `None` where eframe does not measure it, as in
/// tests) and whether it advanced pending work too.
///
/// Where the display's refresh sets the pace, the app keeps most of each frame and this is
/// [`FRAME_BUDGET_SECS`]. Where something outside the app does (a software renderer, which
/// at 1280 x 800 takes 50 to 60 ms a frame on the GPU thread while the page's main thread
/// waits), the work takes half of the time the main thread would idle, up to
/// [`MAX_FRAME_BUDGET_SECS`]: the frames come no slower, and the diagnosis finishes sooner.
/// The share is a feedback: a longer budget makes the next frame's idle time shorter, so the
/// budget settles where `budget = FRAME_BUDGET_SECS + IDLE_SHARE (interval - drawing -
/// budget)`: 25 ms for a 67 ms interval and 7 ms of drawing, so the most. BENCHMARKS.md, "In
/// the browser while it diagnoses".
///
/// The first frame of a job (the previous one did no work) gets the least: the idle time
/// before it was the app at rest, not the renderer's pace, and the frame also draws the
/// workspace the job opened for the first time (33 ms of the first frame's 49 and 52 ms in
/// headless Chromium at 640 x 400 and 1280 x 800, with 16 and 19 ms of work, when it took the
/// most).
pub fn frame_budget_secs(interval_secs: f64, cpu_secs: Option<f64>, previous_worked: bool) -> f64 {
    let idle_secs = match cpu_secs {
        Some(cpu_secs) if previous_worked && interval_secs.is_finite() && cpu_secs.is_finite() => {
            (interval_secs - cpu_secs).max(0.0)
        }
        _ => 0.0,
    };
    (FRAME_BUDGET_SECS + IDLE_SHARE * idle_secs).min(MAX_FRAME_BUDGET_SECS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_paced_by_the_display_keeps_the_least_budget() {
        // Unmeasured (tests, native without a measure): the least budget.
        assert_eq!(frame_budget_secs(0.0167, None, true), FRAME_BUDGET_SECS);
        // 60 Hz with 15 ms of update: under a millisecond more.
        let budget = frame_budget_secs(1.0 / 60.0, Some(0.015), true);
        assert!(budget > FRAME_BUDGET_SECS && budget < FRAME_BUDGET_SECS + 0.001);
        // An update longer than its interval (a measure's jitter) is no idle time.
        assert_eq!(
            frame_budget_secs(0.010, Some(0.020), true),
            FRAME_BUDGET_SECS
        );
        assert_eq!(
            frame_budget_secs(f64::NAN, Some(0.020), true),
            FRAME_BUDGET_SECS
        );
    }

    #[test]
    fn idle_time_goes_to_the_work_up_to_the_most_budget() {
        // A working frame after a long one (2 s): no more than the most.
        assert_eq!(
            frame_budget_secs(2.0, Some(0.005), true),
            MAX_FRAME_BUDGET_SECS
        );
        // The first frame of a job, after the app rested (2 s): the least.
        assert_eq!(
            frame_budget_secs(2.0, Some(0.005), false),
            FRAME_BUDGET_SECS
        );
        // A renderer-bound 67 ms frame with 7 ms of drawing and the budget spent: the budget
        // settles between the least and the most, and the update stays under the interval.
        let (interval_secs, drawing_secs) = (0.067, 0.007);
        let mut budget = FRAME_BUDGET_SECS;
        for _ in 0..50 {
            budget = frame_budget_secs(interval_secs, Some(drawing_secs + budget), true);
        }
        let settled = FRAME_BUDGET_SECS + IDLE_SHARE * (interval_secs - drawing_secs - budget);
        assert!(
            (budget - settled.min(MAX_FRAME_BUDGET_SECS)).abs() < 1e-9,
            "{budget}"
        );
        assert!(budget > 2.0 * FRAME_BUDGET_SECS && budget <= MAX_FRAME_BUDGET_SECS);
        assert!(drawing_secs + budget < interval_secs);
    }
}
