//! The contacts' events and mode switches, and the plant as a [`HybridSystem`] for the
//! integrator.
//!
//! Each contact's mode stays valid while its event function is positive ([`Margins`]): a
//! sliding contact until its sliding velocity reaches zero (it then grips or sticks), a
//! holding one until its force exceeds what it can hold (it then slides), the free mesh until
//! the play closes (the worm strikes), the engaged mesh until it is pulled apart, and the worm
//! until the load starts or stops driving it back (section 3.6). Entering a holding mode
//! applies the inelastic impulse that makes its constraint hold (`Equations::project_velocities`).

use super::equations::{ContactForces, ContactId, Equations, Rows};
use super::integrator::{self, EventLocation, HybridSystem};
use super::state::{Contact, Continuous, Mesh, Modes, PlantError, PlantState, StepReport, Worm};

/// Velocities at or below this are "at rest" for the self-locking decision, m/s.
const REST_VELOCITY_M_PER_S: f64 = 1e-9;

/// How far (N, N m or m/s) a mode must be violated before [`Equations::update_modes`] switches it
/// outside an event: it keeps a switch located at an event from flipping straight back.
pub(super) const SWITCH_TOLERANCE: f64 = 1e-9;

/// How the plant's events are located: at most 8 in a step, the secant and one round of
/// regula falsi. At a 1 ms step one round puts a bouncing ball's landing within 4e-10 of its
/// time and height (the integrator's own tests); a second round would cost an RK4
/// integration per event and change every recorded trace.
const EVENT_LOCATION: EventLocation = EventLocation {
    max_events_per_step: 8,
    refinements: 1,
    switch_tolerance: SWITCH_TOLERANCE,
};

/// The plant's events. Their order is the order ties are broken in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Event {
    /// The sliding tire's wheel speed meets the cart's: it grips.
    TireGrips,
    /// The sliding drive comes to rest: it sticks.
    DriveSticks,
    /// The sliding pivot comes to rest: it sticks.
    PivotSticks,
    /// The play closes on the forward flank: the worm strikes.
    GapClosesForward,
    /// The play closes on the backward flank.
    GapClosesBackward,
    /// The tire's force exceeds its grip: it slips.
    TireSlips,
    /// The drive's force exceeds its stiction: it breaks away.
    DriveBreaks,
    /// The pivot's torque exceeds its stiction: it breaks away.
    PivotBreaks,
    /// The engaged mesh is pulled apart: the worm floats in the play.
    MeshSeparates,
    /// The load starts (or stops) driving the worm back: it locks (or frees).
    WormFlips,
    /// The braking locked worm comes to rest.
    LockedWormStops,
    /// The worm's motion reverses against the direction its mode was decided for.
    MotorReverses,
}

impl Event {
    pub const ALL: [Event; 12] = [
        Event::TireGrips,
        Event::DriveSticks,
        Event::PivotSticks,
        Event::GapClosesForward,
        Event::GapClosesBackward,
        Event::TireSlips,
        Event::DriveBreaks,
        Event::PivotBreaks,
        Event::MeshSeparates,
        Event::WormFlips,
        Event::LockedWormStops,
        Event::MotorReverses,
    ];

    /// The events that end a holding mode because its force is out of bounds.
    const RELEASES: [Event; 5] = [
        Event::TireSlips,
        Event::DriveBreaks,
        Event::PivotBreaks,
        Event::MeshSeparates,
        Event::WormFlips,
    ];

    /// Whether the event enters a holding mode, with the impulse that makes it hold.
    fn is_impact(self) -> bool {
        matches!(
            self,
            Event::TireGrips
                | Event::DriveSticks
                | Event::PivotSticks
                | Event::GapClosesForward
                | Event::GapClosesBackward
        )
    }
}

/// The event functions of a state in given modes, one per [`Event`]: positive while the mode
/// is valid, crossing zero at the event, infinite when the event cannot happen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Margins([f64; Event::ALL.len()]);

impl Margins {
    fn none() -> Self {
        Self([f64::INFINITY; Event::ALL.len()])
    }

    fn of(&self, event: Event) -> f64 {
        self.0[event as usize]
    }

    fn set(&mut self, event: Event, value: f64) {
        self.0[event as usize] = value;
    }
}

impl AsRef<[f64]> for Margins {
    fn as_ref(&self) -> &[f64] {
        &self.0
    }
}

/// The direction a worm is driven in, and whether it comes from its motion (else from the
/// motor's force at rest).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct WormReference {
    direction: f64,
    from_motion: bool,
}

/// What is held over a stretch of a step: the modes, their constraint rows, and the worm's
/// reference direction decided at the stretch's start.
pub struct Frame {
    modes: Modes,
    rows: Rows,
    reference: WormReference,
}

/// A derivative, the contact forces and the event functions at one state.
pub(super) type Evaluation = integrator::Evaluation<Equations>;

impl Equations {
    /// Makes the modes consistent at the current state: releases holding contacts whose force
    /// exceeds its limit (one at a time, the worst first), separates the mesh under tension, and
    /// flips the worm between reversible and locked, each only when violated by more than
    /// [`SWITCH_TOLERANCE`], so that a switch located by an event does not flip back.
    ///
    /// `known` is the evaluation (derivative, contact forces, margins) at this state in the
    /// current modes, when already computed. Returns the evaluation in the final modes, when
    /// one was made, for the next step to start from.
    pub(super) fn update_modes(
        &self,
        state: &mut PlantState,
        control_v: f64,
        known: Option<Evaluation>,
    ) -> Option<Evaluation> {
        state.modes_control_v = control_v;
        if !self.has_switching_contacts() {
            return known;
        }
        let mut known = known;
        for _ in 0..8 {
            let y = Continuous::of(state);
            let evaluation = match known.take() {
                Some(evaluation) => evaluation,
                None => {
                    let (dy, forces) = self.evaluate(&y, &state.modes, control_v).ok()?;
                    let reference = self.worm_reference(&y, control_v);
                    (
                        dy,
                        forces,
                        self.margins(&y, &state.modes, forces, reference),
                    )
                }
            };
            let (_, forces, margins) = evaluation;
            let mut worst: Option<(f64, Event)> = None;
            for event in Event::RELEASES {
                let margin = margins.of(event);
                if margin < -SWITCH_TOLERANCE && worst.is_none_or(|(m, _)| margin < m) {
                    worst = Some((margin, event));
                }
            }
            if let Some((_, which)) = worst {
                self.switch(state, which, forces);
                if self.is_impact(which) {
                    self.project_velocities(state).ok()?;
                }
                continue;
            }
            // A locked worm that has started moving by its own force brakes from now on.
            if let Worm::Locked { direction: 0.0, .. } = state.modes.worm {
                if state.motor_velocity_m_per_s.abs() > REST_VELOCITY_M_PER_S {
                    state.modes.worm = self.locked_worm(state.motor_velocity_m_per_s);
                    continue;
                }
            }
            return Some(evaluation);
        }
        None
    }

    /// Whether the event enters a holding mode, with the impulse that makes it hold. Before a
    /// self-locking worm the mesh coming apart is one too: the worm the motor lets go of
    /// holds the moving wheel.
    fn is_impact(&self, event: Event) -> bool {
        event.is_impact()
            || (event == Event::MeshSeparates && self.drive.transmission.play_before_lock)
    }

    /// Whether any contact can change mode (otherwise every contact always holds).
    fn has_switching_contacts(&self) -> bool {
        let transmission = &self.drive.transmission;
        self.drive.grip.is_some()
            || transmission.play_m.is_some()
            || transmission.back_drive_efficiency.is_some()
            || self.drive.friction.is_some()
            || self.pivot_friction.is_some()
    }

    /// The locked worm for a motor velocity: braking in the direction of motion, or holding at
    /// rest.
    fn locked_worm(&self, motor_velocity_m_per_s: f64) -> Worm {
        let efficiency = self.drive.transmission.back_drive_efficiency.unwrap_or(0.0);
        if motor_velocity_m_per_s.abs() > REST_VELOCITY_M_PER_S {
            Worm::Locked {
                motor_share: efficiency,
                direction: motor_velocity_m_per_s.signum(),
            }
        } else {
            Worm::Locked {
                motor_share: 0.0,
                direction: 0.0,
            }
        }
    }

    /// The direction the worm is being driven in: its motion, or at rest its motor's own force
    /// (0 when there is neither).
    fn worm_reference(&self, y: &Continuous, control_v: f64) -> WormReference {
        if self.drive.transmission.back_drive_efficiency.is_none() {
            return WormReference {
                direction: 0.0,
                from_motion: false,
            };
        }
        let motor_velocity = y.motor_velocity_m_per_s;
        if motor_velocity.abs() > REST_VELOCITY_M_PER_S {
            return WormReference {
                direction: motor_velocity.signum(),
                from_motion: true,
            };
        }
        let current_a = self.current_a(control_v, motor_velocity, y.motor_current_a);
        let own_force_n = self.drive.driver.force_per_current_n_per_a() * current_a;
        WormReference {
            direction: if own_force_n == 0.0 {
                0.0
            } else {
                own_force_n.signum()
            },
            from_motion: false,
        }
    }

    /// The event functions of the state in the given modes, with the contact forces there.
    ///
    /// `reference` is the worm's driven direction at the start of the step
    /// ([`Self::worm_reference`]), held over the step: the worm's mode is decided relative to
    /// it, and its motion reversing is an event of its own.
    fn margins(
        &self,
        y: &Continuous,
        modes: &Modes,
        forces: ContactForces,
        reference: WormReference,
    ) -> Margins {
        let mut m = Margins::none();
        match (modes.tire, &self.drive.grip) {
            (Contact::Sliding { direction }, _) => m.set(
                Event::TireGrips,
                (y.wheel_velocity_m_per_s - y.cart_velocity_m_per_s) * direction,
            ),
            (Contact::Holding, Some(grip)) => {
                let (static_n, _) = grip.limits_n(y.cart_velocity_m_per_s);
                m.set(
                    Event::TireSlips,
                    static_n - forces.of(ContactId::Tire).abs(),
                );
            }
            (Contact::Holding, None) => {}
        }
        // A friction contact: sliding until its velocity reaches zero, holding until its
        // force exceeds the stiction.
        let mut friction =
            |contact: Contact, velocity: f64, stiction: f64, id, [sticks, breaks]: [Event; 2]| {
                match contact {
                    Contact::Sliding { direction } => m.set(sticks, velocity * direction),
                    Contact::Holding => m.set(breaks, stiction - forces.of(id).abs()),
                }
            };
        if let Some(drive) = &self.drive.friction {
            friction(
                modes.drive,
                y.motor_velocity_m_per_s,
                drive.static_force_n,
                ContactId::Drive,
                [Event::DriveSticks, Event::DriveBreaks],
            );
        }
        if let Some(pivot) = &self.pivot_friction {
            friction(
                modes.pivot,
                y.angular_velocity_rad_per_s,
                pivot.static_torque_nm,
                ContactId::Pivot,
                [Event::PivotSticks, Event::PivotBreaks],
            );
        }
        let transmission = &self.drive.transmission;
        match (modes.mesh, transmission.play_m) {
            (Mesh::Free, Some(play)) => {
                m.set(Event::GapClosesForward, 0.5 * play - y.mesh_gap_m);
                m.set(Event::GapClosesBackward, y.mesh_gap_m + 0.5 * play);
            }
            (Mesh::Engaged { side }, _) => {
                let mesh_on_motor_n = forces.of(ContactId::Mesh);
                let on_wheel_n = -mesh_on_motor_n;
                if side != 0 {
                    // Compressive while the mesh pushes the wheel towards the flank's side.
                    m.set(Event::MeshSeparates, on_wheel_n * f64::from(side));
                }
                if transmission.back_drive_efficiency.is_some() {
                    if reference.from_motion {
                        m.set(
                            Event::MotorReverses,
                            y.motor_velocity_m_per_s * reference.direction,
                        );
                    }
                    let reference = reference.direction;
                    let flips = match modes.worm {
                        // Valid while the mesh does not push the worm along: not back-driven.
                        Worm::Reversible if reference == 0.0 => -mesh_on_motor_n.abs(),
                        Worm::Reversible => -mesh_on_motor_n * reference,
                        // Valid while the mesh brakes the wheel (or simply holds at rest).
                        Worm::Locked { .. } if reference == 0.0 => f64::INFINITY,
                        Worm::Locked { .. } => -on_wheel_n * reference,
                    };
                    m.set(Event::WormFlips, flips);
                    if let Worm::Locked { direction, .. } = modes.worm {
                        if direction != 0.0 {
                            m.set(Event::LockedWormStops, y.motor_velocity_m_per_s * direction);
                        }
                    }
                }
            }
            (Mesh::Free, None) => {}
        }
        m
    }

    /// Applies the mode switch of one event at the current state.
    fn switch(&self, state: &mut PlantState, event: Event, forces: ContactForces) {
        let direction_of = |force: f64| if force < 0.0 { -1.0 } else { 1.0 };
        match event {
            Event::TireGrips => state.modes.tire = Contact::Holding,
            Event::DriveSticks => state.modes.drive = Contact::Holding,
            Event::PivotSticks => state.modes.pivot = Contact::Holding,
            Event::GapClosesForward | Event::GapClosesBackward => {
                let play = self.drive.transmission.play_m.unwrap_or(0.0);
                let side: i8 = if event == Event::GapClosesForward {
                    1
                } else {
                    -1
                };
                state.mesh_gap_m = 0.5 * play * f64::from(side);
                state.modes.mesh = Mesh::Engaged { side };
            }
            // The wheel slips the way the tire was pushing the cart (traction -λ).
            Event::TireSlips => {
                state.modes.tire = Contact::Sliding {
                    direction: direction_of(-forces.of(ContactId::Tire)),
                }
            }
            // The drive or stick moves against the holding force that could not hold it.
            Event::DriveBreaks => {
                state.modes.drive = Contact::Sliding {
                    direction: -direction_of(forces.of(ContactId::Drive)),
                }
            }
            Event::PivotBreaks => {
                state.modes.pivot = Contact::Sliding {
                    direction: -direction_of(forces.of(ContactId::Pivot)),
                }
            }
            Event::MeshSeparates => {
                state.modes.mesh = Mesh::Free;
                state.modes.worm = Worm::Reversible;
            }
            Event::WormFlips => {
                state.modes.worm = match state.modes.worm {
                    Worm::Reversible => self.locked_worm(state.motor_velocity_m_per_s),
                    Worm::Locked { .. } => Worm::Reversible,
                };
            }
            Event::LockedWormStops => {
                state.modes.worm = Worm::Locked {
                    motor_share: 0.0,
                    direction: 0.0,
                };
            }
            // The reversal only ends the step's reference; the modes are decided afresh.
            Event::MotorReverses => {}
        }
    }

    /// One integration step of `step_secs` with its events.
    pub(super) fn step_with_events(
        &self,
        state: &mut PlantState,
        control_v: f64,
        step_secs: f64,
        report: &mut StepReport,
        cache: &mut Option<Evaluation>,
    ) -> Result<(), PlantError> {
        integrator::step(
            self,
            state,
            control_v,
            step_secs,
            EVENT_LOCATION,
            report,
            cache,
        )
    }
}

impl HybridSystem for Equations {
    type State = PlantState;
    type Continuous = Continuous;
    type Frame = Frame;
    type Forces = ContactForces;
    type Margins = Margins;
    /// The control voltage, V.
    type Input = f64;
    type Report = StepReport;
    type Error = PlantError;

    #[inline]
    fn continuous(&self, state: &PlantState) -> Continuous {
        Continuous::of(state)
    }

    #[inline]
    fn store(&self, state: &mut PlantState, y: &Continuous) -> Result<(), PlantError> {
        y.store(state)
    }

    #[inline]
    fn frame(&self, state: &PlantState, y: &Continuous, control_v: f64) -> Frame {
        Frame {
            modes: state.modes,
            rows: self.constraints(&state.modes),
            reference: self.worm_reference(y, control_v),
        }
    }

    #[inline]
    fn derivative(
        &self,
        frame: &Frame,
        y: &Continuous,
        control_v: f64,
    ) -> Result<(Continuous, ContactForces), PlantError> {
        self.evaluate_with(y, &frame.modes, &frame.rows, control_v)
    }

    #[inline]
    fn margins(&self, frame: &Frame, y: &Continuous, forces: ContactForces) -> Margins {
        Equations::margins(self, y, &frame.modes, forces, frame.reference)
    }

    #[inline]
    fn observe(&self, frame: &Frame, forces: ContactForces, report: &mut StepReport) {
        report.peak_mesh_force_n = report
            .peak_mesh_force_n
            .max(self.mesh_force_on_wheel_n(&frame.modes, forces).abs());
    }

    fn on_event(
        &self,
        state: &mut PlantState,
        event: usize,
        forces: ContactForces,
        control_v: f64,
        step_secs: f64,
        report: &mut StepReport,
    ) -> Result<Option<Evaluation>, PlantError> {
        let event = Event::ALL[event];
        self.switch(state, event, forces);
        if self.is_impact(event) {
            let impulse_n_s = self.project_velocities(state)?;
            // An impulse counts as impulse / step in the peak force.
            report.peak_mesh_force_n = report.peak_mesh_force_n.max(impulse_n_s.abs() / step_secs);
        }
        Ok(self.update_modes(state, control_v, None))
    }

    #[inline]
    fn count_event(&self, report: &mut StepReport) {
        report.events += 1;
    }

    #[inline]
    fn settle(
        &self,
        state: &mut PlantState,
        frame: &Frame,
        end: Evaluation,
        control_v: f64,
    ) -> Option<Evaluation> {
        let (derivative, forces, margins) = end;
        // The margins at the end hold for the next step if the worm's reference is the same.
        let y = Continuous::of(state);
        let next_reference = self.worm_reference(&y, control_v);
        let margins = if next_reference == frame.reference {
            margins
        } else {
            Equations::margins(self, &y, &frame.modes, forces, next_reference)
        };
        self.update_modes(state, control_v, Some((derivative, forces, margins)))
    }
}
