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

/// The longest update the budget aims at, s: the drawing and the budget together. A step of
/// work overruns the budget by up to about 11 ms in the browser (the longest updates at the
/// most budget, 24 ms, held 23 to 35 ms of work; BENCHMARKS.md), so an update planned at
/// 38 ms stays under 50 ms, 20 frames a second, when the drawing does not grow from one frame
/// to the next.
pub const UPDATE_TARGET_SECS: f64 = 0.038;

/// The time this frame gives pending work, s, from the previous frame: its interval, the
/// app's CPU time in it (eframe's `cpu_usage`; `None` where eframe does not measure it, as in
/// tests) and the time its pending work took (`None` if it had none).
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
/// The budget also leaves room for the frame's own drawing, taken to be the previous frame's
/// (its CPU time less its work): work and drawing together stay within
/// [`UPDATE_TARGET_SECS`], and never below the least budget. At 1280 x 800 the browser's
/// drawing takes 15 to 25 ms, so a 24 ms budget made 40 to 56 ms updates.
///
/// The first frame of a job (the previous one did no work) gets the least: the idle time
/// before it was the app at rest, not the renderer's pace, and the frame also draws the
/// workspace the job opened for the first time (33 ms of the first frame's 49 and 52 ms in
/// headless Chromium at 640 x 400 and 1280 x 800, with 16 and 19 ms of work, when it took the
/// most).
pub fn frame_budget_secs(
    interval_secs: f64,
    cpu_secs: Option<f64>,
    previous_work_secs: Option<f64>,
) -> f64 {
    let (Some(cpu_secs), Some(work_secs)) = (cpu_secs, previous_work_secs) else {
        return FRAME_BUDGET_SECS;
    };
    if !(interval_secs.is_finite() && cpu_secs.is_finite() && work_secs.is_finite()) {
        return FRAME_BUDGET_SECS;
    }
    let idle_secs = (interval_secs - cpu_secs).max(0.0);
    let drawing_secs = (cpu_secs - work_secs).max(0.0);
    (FRAME_BUDGET_SECS + IDLE_SHARE * idle_secs)
        .min(MAX_FRAME_BUDGET_SECS)
        .min(UPDATE_TARGET_SECS - drawing_secs)
        .max(FRAME_BUDGET_SECS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_paced_by_the_display_keeps_the_least_budget() {
        // Unmeasured (tests, native without a measure): the least budget.
        assert_eq!(
            frame_budget_secs(0.0167, None, Some(0.008)),
            FRAME_BUDGET_SECS
        );
        // 60 Hz with 15 ms of update: under a millisecond more.
        let budget = frame_budget_secs(1.0 / 60.0, Some(0.015), Some(0.008));
        assert!(budget > FRAME_BUDGET_SECS && budget < FRAME_BUDGET_SECS + 0.001);
        // An update longer than its interval (a measure's jitter) is no idle time.
        assert_eq!(
            frame_budget_secs(0.010, Some(0.020), Some(0.008)),
            FRAME_BUDGET_SECS
        );
        assert_eq!(
            frame_budget_secs(f64::NAN, Some(0.020), Some(0.008)),
            FRAME_BUDGET_SECS
        );
    }

    #[test]
    fn idle_time_goes_to_the_work_up_to_the_most_budget() {
        // A working frame after a long one (2 s): no more than the most.
        assert_eq!(
            frame_budget_secs(2.0, Some(0.005), Some(0.002)),
            MAX_FRAME_BUDGET_SECS
        );
        // The first frame of a job, after the app rested (2 s): the least.
        assert_eq!(frame_budget_secs(2.0, Some(0.005), None), FRAME_BUDGET_SECS);
        // A renderer-bound 67 ms frame with 7 ms of drawing and the budget spent: the budget
        // settles between the least and the most, and the update stays under the interval.
        let (interval_secs, drawing_secs) = (0.067, 0.007);
        let mut budget = FRAME_BUDGET_SECS;
        for _ in 0..50 {
            budget = frame_budget_secs(interval_secs, Some(drawing_secs + budget), Some(budget));
        }
        let settled = FRAME_BUDGET_SECS + IDLE_SHARE * (interval_secs - drawing_secs - budget);
        assert!(
            (budget - settled.min(MAX_FRAME_BUDGET_SECS)).abs() < 1e-9,
            "{budget}"
        );
        assert!(budget > 2.0 * FRAME_BUDGET_SECS && budget <= MAX_FRAME_BUDGET_SECS);
        assert!(drawing_secs + budget < interval_secs);
    }

    #[test]
    fn the_work_leaves_room_for_the_drawing() {
        // A renderer-bound frame (67 ms) whose drawing took 25 ms: the budget stops where
        // the two reach the update's target, short of the most.
        let drawing_secs = 0.025;
        let budget = frame_budget_secs(0.067, Some(drawing_secs + 0.012), Some(0.012));
        assert!(
            (budget + drawing_secs - UPDATE_TARGET_SECS).abs() < 1e-12,
            "{budget}"
        );
        assert!(budget < MAX_FRAME_BUDGET_SECS);
        // A drawing longer than the target still leaves the least budget: the work goes on.
        assert_eq!(
            frame_budget_secs(0.090, Some(0.050), Some(0.008)),
            FRAME_BUDGET_SECS
        );
        // A drawing of 7 ms leaves the most.
        assert_eq!(
            frame_budget_secs(2.0, Some(0.015), Some(0.008)),
            MAX_FRAME_BUDGET_SECS
        );
    }
}
