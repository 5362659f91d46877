//! The hybrid integrator: RK4 with the discrete modes frozen over a step, and events located
//! inside it (Hairer, Nørsett and Wanner, *Solving Ordinary Differential Equations I*,
//! section II.6, "event location"; the switched-system view of Acary and Brogliato,
//! *Numerical Methods for Nonsmooth Dynamical Systems*, chapter 9).
//!
//! A [`HybridSystem`] gives its continuous derivative in frozen modes and its event functions
//! (positive while the modes are valid, crossing zero at an event, infinite where an event
//! cannot happen). [`step`] integrates one step of RK4, looks at every event function at the
//! step's end, and when one has crossed, finds the earliest crossing by the secant and
//! [`EventLocation::refinements`] rounds of regula falsi, integrates to it, lets the system
//! switch its modes there (and apply an impulse, such as an impact), and integrates the rest
//! of the step in the new modes. The event time is as accurate as the secant on the step's
//! RK4 solution; the integrator has no step-size control of its own (the caller's step is
//! its step).
//!
//! The plant ([`super::Plant`]) is one such system; the tests below are two with answers
//! known in closed form: a ball bouncing with restitution and a block sliding to rest under
//! Coulomb friction.

/// A continuous state as the integrator combines it.
pub trait Vector: Copy {
    /// `self + h k`.
    fn axpy(&self, h: f64, k: &Self) -> Self;
    /// RK4's combination `self + h/6 (k1 + 2 k2 + 2 k3 + k4)`.
    fn rk4_combination(&self, h: f64, k: [&Self; 4]) -> Self;
}

impl<const N: usize> Vector for [f64; N] {
    fn axpy(&self, h: f64, k: &Self) -> Self {
        let mut out = *self;
        for i in 0..N {
            out[i] += h * k[i];
        }
        out
    }

    fn rk4_combination(&self, h: f64, k: [&Self; 4]) -> Self {
        let [k1, k2, k3, k4] = k;
        let mut out = *self;
        for i in 0..N {
            out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        out
    }
}

/// A derivative, the forces that came with it, and the event functions there: what one
/// evaluation of a system yields, kept between steps while the modes do not change.
pub type Evaluation<S> = (
    <S as HybridSystem>::Continuous,
    <S as HybridSystem>::Forces,
    <S as HybridSystem>::Margins,
);

/// A system whose continuous state flows in discrete modes and whose modes switch at events.
pub trait HybridSystem {
    /// The whole state, continuous and discrete.
    type State;
    /// The continuous part, as the integrator combines it.
    type Continuous: Vector;
    /// What is held over a step: the modes and whatever the system derives from them.
    type Frame;
    /// What an evaluation yields beside the derivative (contact forces, say).
    type Forces: Copy;
    /// The event functions, one per event, indexed as the system numbers its events.
    type Margins: AsRef<[f64]> + Copy;
    /// The input, held over the step.
    type Input: Copy;
    /// What the system reports of a step (peak forces, events counted).
    type Report;
    type Error;

    fn continuous(&self, state: &Self::State) -> Self::Continuous;
    /// Writes the continuous part back; an error when it is not finite.
    fn store(&self, state: &mut Self::State, y: &Self::Continuous) -> Result<(), Self::Error>;
    /// The frame of the modes at the start of a step.
    fn frame(&self, state: &Self::State, y: &Self::Continuous, input: Self::Input) -> Self::Frame;
    /// The derivative of `y` in the frame's modes, and the forces with it.
    fn derivative(
        &self,
        frame: &Self::Frame,
        y: &Self::Continuous,
        input: Self::Input,
    ) -> Result<(Self::Continuous, Self::Forces), Self::Error>;
    /// The event functions at `y` in the frame's modes.
    fn margins(
        &self,
        frame: &Self::Frame,
        y: &Self::Continuous,
        forces: Self::Forces,
    ) -> Self::Margins;
    /// Looks at the evaluation that starts each stretch of a step (a peak force, say).
    fn observe(&self, frame: &Self::Frame, forces: Self::Forces, report: &mut Self::Report);
    /// Switches the modes for event `event` at the current state (whose forces in the old
    /// modes are `forces`) and applies its impulse, if it has one. Returns the evaluation in
    /// the new modes when it made one. `step_secs` is the whole step's length.
    fn on_event(
        &self,
        state: &mut Self::State,
        event: usize,
        forces: Self::Forces,
        input: Self::Input,
        step_secs: f64,
        report: &mut Self::Report,
    ) -> Result<Option<Evaluation<Self>>, Self::Error>;
    /// Counts an event in the report.
    fn count_event(&self, report: &mut Self::Report);
    /// Makes the modes consistent after a stretch ended without an event; `end` is the
    /// evaluation at the stretch's end in its frame. Returns the evaluation in the final
    /// modes, when known, for the next step to start from.
    fn settle(
        &self,
        state: &mut Self::State,
        frame: &Self::Frame,
        end: Evaluation<Self>,
        input: Self::Input,
    ) -> Option<Evaluation<Self>>;
}

/// How events are located within a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventLocation {
    /// Events handled in one step at most; more are left to the next step.
    pub max_events_per_step: u32,
    /// Rounds of regula falsi after the secant (each one RK4 integration to the guess).
    pub refinements: u32,
    /// How far an event function must start on the wrong side of zero, and go further, to
    /// be an event at once (a mode entered with the wrong sign).
    pub switch_tolerance: f64,
}

/// One RK4 step of `h` in the frame's modes from `y`, whose derivative `k1` is known.
fn rk4<S: HybridSystem>(
    system: &S,
    frame: &S::Frame,
    y: &S::Continuous,
    k1: &S::Continuous,
    input: S::Input,
    h: f64,
) -> Result<S::Continuous, S::Error> {
    let (k2, _) = system.derivative(frame, &y.axpy(0.5 * h, k1), input)?;
    let (k3, _) = system.derivative(frame, &y.axpy(0.5 * h, &k2), input)?;
    let (k4, _) = system.derivative(frame, &y.axpy(h, &k3), input)?;
    Ok(y.rk4_combination(h, [k1, &k2, &k3, &k4]))
}

/// The earliest event in a stretch whose event functions were `g0` at its start and `g1` at
/// its end: the crossing from valid (> 0) to invalid (<= 0) that the secant puts first, or
/// a mode that starts on its boundary and leaves the valid side (entered with the wrong
/// sign), at once. Ties go to the lower index.
fn earliest_crossing(g0: &[f64], g1: &[f64], switch_tolerance: f64) -> Option<(f64, usize)> {
    let mut earliest: Option<(f64, usize)> = None;
    for (k, (&start, &end)) in g0.iter().zip(g1).enumerate() {
        if !start.is_finite() || !end.is_finite() || end > 0.0 {
            continue;
        }
        let fraction = if start > 0.0 {
            (start / (start - end)).clamp(0.0, 1.0)
        } else if end < start && end < -switch_tolerance {
            0.0
        } else {
            continue;
        };
        if earliest.is_none_or(|(f, _)| fraction < f) {
            earliest = Some((fraction, k));
        }
    }
    earliest
}

/// Integrates `state` over `step_secs` with `input` held, handling its events. `cache`
/// carries the evaluation at the current state between steps while the modes do not change.
pub fn step<S: HybridSystem>(
    system: &S,
    state: &mut S::State,
    input: S::Input,
    step_secs: f64,
    location: EventLocation,
    report: &mut S::Report,
    cache: &mut Option<Evaluation<S>>,
) -> Result<(), S::Error> {
    let mut remaining_secs = step_secs;
    let mut events = 0;
    while remaining_secs > 0.0 {
        let y0 = system.continuous(state);
        let frame = system.frame(state, &y0, input);
        // The evaluation at the start, read where it is kept (it is replaced at the end).
        let (k0, f0, g0) = match cache {
            Some(known) => &*known,
            None => {
                let (k0, f0) = system.derivative(&frame, &y0, input)?;
                &*cache.insert((k0, f0, system.margins(&frame, &y0, f0)))
            }
        };
        let f0 = *f0;
        system.observe(&frame, f0, report);
        let y1 = rk4(system, &frame, &y0, k0, input, remaining_secs)?;
        let (k1, f1) = system.derivative(&frame, &y1, input)?;
        let g1 = system.margins(&frame, &y1, f1);
        let crossing = earliest_crossing(g0.as_ref(), g1.as_ref(), location.switch_tolerance);
        let Some((fraction, which)) = crossing.filter(|_| events < location.max_events_per_step)
        else {
            system.store(state, &y1)?;
            *cache = system.settle(state, &frame, (k1, f1, g1), input);
            return Ok(());
        };
        events += 1;
        system.count_event(report);
        // Regula falsi within the bracket that holds the crossing: integrate to the guess,
        // look at the event function there, and interpolate again.
        let mut fraction = fraction;
        let (mut low, mut g_low) = (0.0, g0.as_ref()[which]);
        let (mut high, mut g_high) = (1.0, g1.as_ref()[which]);
        for _ in 0..location.refinements {
            if fraction <= 0.0 || fraction >= 1.0 {
                break;
            }
            let y_guess = rk4(system, &frame, &y0, k0, input, fraction * remaining_secs)?;
            let (_, f_guess) = system.derivative(&frame, &y_guess, input)?;
            let g_guess = system.margins(&frame, &y_guess, f_guess).as_ref()[which];
            if !g_guess.is_finite() {
                break;
            }
            let next = if g_guess > 0.0 {
                fraction + (high - fraction) * g_guess / (g_guess - g_high)
            } else {
                low + (fraction - low) * g_low / (g_low - g_guess)
            }
            .clamp(0.0, 1.0);
            if g_guess > 0.0 {
                (low, g_low) = (fraction, g_guess);
            } else {
                (high, g_high) = (fraction, g_guess);
            }
            fraction = next;
        }
        let event_secs = fraction * remaining_secs;
        if event_secs > 0.0 {
            let y_event = rk4(system, &frame, &y0, k0, input, event_secs)?;
            system.store(state, &y_event)?;
        }
        let (_, at_event) = system.derivative(&frame, &system.continuous(state), input)?;
        *cache = system.on_event(state, which, at_event, input, step_secs, report)?;
        remaining_secs -= event_secs;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const GRAVITY_M_PER_S2: f64 = 9.81;

    /// A ball dropped from rest onto the floor, bouncing back with `restitution` times its
    /// speed: one mode, one event (the height reaching zero while falling), an impulse at it.
    /// The continuous state carries a clock, (height m, velocity m/s, time s), so that the
    /// state at an event says when it happened.
    struct Ball {
        restitution: f64,
    }

    /// Each bounce's time, s, and the apex height it leads to, m.
    type Bounces = Vec<(f64, f64)>;

    impl HybridSystem for Ball {
        type State = [f64; 3];
        type Continuous = [f64; 3];
        type Frame = ();
        type Forces = ();
        type Margins = [f64; 1];
        type Input = ();
        type Report = Bounces;
        type Error = String;

        fn continuous(&self, state: &[f64; 3]) -> [f64; 3] {
            *state
        }
        fn store(&self, state: &mut [f64; 3], y: &[f64; 3]) -> Result<(), String> {
            *state = *y;
            Ok(())
        }
        fn frame(&self, _: &[f64; 3], _: &[f64; 3], _: ()) {}
        fn derivative(&self, _: &(), y: &[f64; 3], _: ()) -> Result<([f64; 3], ()), String> {
            Ok(([y[1], -GRAVITY_M_PER_S2, 1.0], ()))
        }
        fn margins(&self, _: &(), y: &[f64; 3], _: ()) -> [f64; 1] {
            [if y[1] < 0.0 { y[0] } else { f64::INFINITY }]
        }
        fn observe(&self, _: &(), _: (), _: &mut Bounces) {}
        fn on_event(
            &self,
            state: &mut [f64; 3],
            _: usize,
            _: (),
            _: (),
            _: f64,
            bounces: &mut Bounces,
        ) -> Result<Option<Evaluation<Self>>, String> {
            state[1] *= -self.restitution;
            let apex_m = state[0] + state[1] * state[1] / (2.0 * GRAVITY_M_PER_S2);
            bounces.push((state[2], apex_m));
            Ok(None)
        }
        fn count_event(&self, _: &mut Bounces) {}
        fn settle(
            &self,
            _: &mut [f64; 3],
            _: &(),
            end: Evaluation<Self>,
            _: (),
        ) -> Option<Evaluation<Self>> {
            Some(end)
        }
    }

    /// A block sliding on a floor with Coulomb friction, pushed along by a constant force
    /// below the static limit: it slides (mode +1 or -1, its direction) until its velocity
    /// reaches zero, then sticks (mode 0) for good. State (position m, velocity m/s, time s).
    struct Block {
        friction_n: f64,
        static_friction_n: f64,
        push_n: f64,
        mass_kg: f64,
    }

    /// The state and the mode.
    type BlockState = ([f64; 3], f64);

    impl HybridSystem for Block {
        type State = BlockState;
        type Continuous = [f64; 3];
        type Frame = f64;
        /// The friction force, N.
        type Forces = f64;
        /// (the sliding block stops, the stuck block breaks away).
        type Margins = [f64; 2];
        type Input = ();
        /// The times of the events, s.
        type Report = Vec<f64>;
        type Error = String;

        fn continuous(&self, state: &BlockState) -> [f64; 3] {
            state.0
        }
        fn store(&self, state: &mut BlockState, y: &[f64; 3]) -> Result<(), String> {
            state.0 = *y;
            Ok(())
        }
        fn frame(&self, state: &BlockState, _: &[f64; 3], _: ()) -> f64 {
            state.1
        }
        fn derivative(&self, mode: &f64, y: &[f64; 3], _: ()) -> Result<([f64; 3], f64), String> {
            // Stuck, the friction holds the push; sliding, it opposes the motion.
            let (friction_n, acceleration) = if *mode == 0.0 {
                (-self.push_n, 0.0)
            } else {
                let friction_n = -self.friction_n * mode;
                (friction_n, (self.push_n + friction_n) / self.mass_kg)
            };
            Ok(([y[1], acceleration, 1.0], friction_n))
        }
        fn margins(&self, mode: &f64, y: &[f64; 3], friction_n: f64) -> [f64; 2] {
            if *mode == 0.0 {
                [f64::INFINITY, self.static_friction_n - friction_n.abs()]
            } else {
                [y[1] * mode, f64::INFINITY]
            }
        }
        fn observe(&self, _: &f64, _: f64, _: &mut Vec<f64>) {}
        fn on_event(
            &self,
            state: &mut BlockState,
            event: usize,
            _: f64,
            _: (),
            _: f64,
            events: &mut Vec<f64>,
        ) -> Result<Option<Evaluation<Self>>, String> {
            events.push(state.0[2]);
            if event == 0 {
                state.1 = 0.0;
                state.0[1] = 0.0;
            } else {
                state.1 = self.push_n.signum();
            }
            Ok(None)
        }
        fn count_event(&self, _: &mut Vec<f64>) {}
        fn settle(
            &self,
            _: &mut BlockState,
            _: &f64,
            end: Evaluation<Self>,
            _: (),
        ) -> Option<Evaluation<Self>> {
            Some(end)
        }
    }

    fn relative(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    /// The bounces' times and apex heights against the closed form: dropped from h_0 at
    /// rest, the ball lands at √(2 h_0 / g) with speed v_0 = √(2 g h_0); each bounce leaves
    /// with e times the landing speed, so the n-th apex is e^(2n) h_0 and the flight from the
    /// n-th landing to the next is 2 e^n v_0 / g. RK4 is exact on free flight (a quadratic),
    /// so what is measured is the event location.
    #[test]
    fn a_bouncing_ball_lands_and_rises_as_the_closed_form_says() {
        let (restitution, drop_m) = (0.8, 1.0);
        let ball = Ball { restitution };
        let g = GRAVITY_M_PER_S2;
        let landing_speed = (2.0 * g * drop_m).sqrt();
        // (step, rounds of regula falsi, bounces within 1e-9). Each location leaves an
        // absolute error in the height at the bounce that the later, lower apexes inherit, so
        // the relative error grows from bounce to bounce. With the plant's location (one
        // round) at its 1 ms step it was 3.6e-10, 3.7e-10 and 4.5e-10 on the first three
        // apexes and 3.7e-9 on the fourth; a second round brings all six under 4e-11, and at a
        // 10 ms step four rounds do the same.
        for (step_secs, refinements, bounces_within) in [(1e-3, 1, 3), (1e-3, 2, 6), (1e-2, 4, 6)] {
            let location = EventLocation {
                max_events_per_step: 8,
                refinements,
                switch_tolerance: 1e-9,
            };
            let mut state = [drop_m, 0.0, 0.0];
            let mut bounces = Vec::new();
            let mut cache = None;
            for _ in 0..(4.0 / step_secs) as usize {
                step(
                    &ball,
                    &mut state,
                    (),
                    step_secs,
                    location,
                    &mut bounces,
                    &mut cache,
                )
                .expect("steps");
            }
            assert!(bounces.len() >= 6, "{} bounces", bounces.len());
            let mut expected_secs = (2.0 * drop_m / g).sqrt();
            for (n, (time_secs, apex_m)) in bounces.iter().take(bounces_within).enumerate() {
                let expected_apex_m = restitution.powi(2 * (n as i32 + 1)) * drop_m;
                assert!(
                    relative(*time_secs, expected_secs) < 1e-9,
                    "step {step_secs} s, {refinements} refinements, bounce {n} at {time_secs} s, \
                     the closed form says {expected_secs} s"
                );
                assert!(
                    relative(*apex_m, expected_apex_m) < 1e-9,
                    "step {step_secs} s, {refinements} refinements, apex {n} {apex_m} m, the \
                     closed form says {expected_apex_m} m"
                );
                expected_secs += 2.0 * restitution.powi(n as i32 + 1) * landing_speed / g;
            }
        }
    }

    /// Sliding at v_0 against friction F_c while pushed along by P (|P| < F_s), the block
    /// decelerates at (F_c - P)/m, sticks at t = m v_0 / (F_c - P) and x = m v_0² / (2 (F_c -
    /// P)), and stays there: stuck, the friction needed is |P|, within the static limit.
    #[test]
    fn a_block_under_coulomb_friction_sticks_when_the_closed_form_says_and_stays() {
        let block = Block {
            friction_n: 2.0,
            static_friction_n: 2.5,
            push_n: 0.5,
            mass_kg: 0.7,
        };
        let start_velocity = 1.3;
        let deceleration = (block.friction_n - block.push_n) / block.mass_kg;
        let stick_secs = start_velocity / deceleration;
        let stick_at_m = start_velocity * start_velocity / (2.0 * deceleration);
        let location = EventLocation {
            max_events_per_step: 8,
            refinements: 1,
            switch_tolerance: 1e-9,
        };
        let mut state = ([0.0, start_velocity, 0.0], 1.0);
        let mut events = Vec::new();
        let mut cache = None;
        for _ in 0..300 {
            step(
                &block,
                &mut state,
                (),
                0.01,
                location,
                &mut events,
                &mut cache,
            )
            .expect("steps");
        }
        assert_eq!(
            events.len(),
            1,
            "one event, the stick, and no release: {events:?}"
        );
        assert!(
            relative(events[0], stick_secs) < 1e-9,
            "stuck at {} s, the closed form says {stick_secs} s",
            events[0]
        );
        assert_eq!(state.1, 0.0, "still stuck");
        assert!(
            relative(state.0[0], stick_at_m) < 1e-9 && state.0[1] == 0.0,
            "it stays where it stuck, {stick_at_m} m: {:?}",
            state.0
        );
    }
}
