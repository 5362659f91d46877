//! The app's panels, one file each. Each is a function that reads the state and returns what
//! the user asked for ([`Action`]s); the app carries them out after the panel is drawn, so no
//! panel changes the state itself (as rerun's widgets send `TimeControlCommand`s and egui's
//! demo app its `Command`s).
//!
//! The simulator's: the run bar with its file menu ([`run_bar`]), the tuning panel
//! ([`tuning`]) with the labs ([`labs`]) and the rig ([`rig`], its facts in a window), the traces ([`traces`]), the root locus
//! ([`locus`]), the LQR design's poles ([`lqr`]) and the closed-loop response ([`response`]),
//! the keys and their help ([`help`]), and the layout of the central panel, lecture mode's
//! among it ([`lecture`]). The cart and drive view and the measurement workspace are the
//! app's `cart_view`, `drive_view` and `measure_view`.

pub mod help;
pub mod labs;
pub mod lecture;
pub mod locus;
pub mod lqr;
pub mod plane;
pub mod response;
pub mod rig;
pub mod run_bar;
pub mod traces;
pub mod tuning;

use super::state::AppCommand;

/// The ids (`egui::Id::unique` of these) of the simulator's three trace plots, top to bottom:
/// angle, position, and control voltage with motor current. egui_plot keeps each plot's
/// bounds and screen frame under its id (`egui_plot::PlotMemory`), where tests read them.
pub const TRACE_PLOTS: [&str; 3] = ["angle_trace", "position_trace", "drive_trace"];

/// The root-locus plot's name; egui_plot keeps its memory under `egui::Id::unique` of it.
pub const LOCUS_PLOT: &str = "root_locus";

/// The LQR pole plot's name, as [`LOCUS_PLOT`].
pub const LQR_PLOT: &str = "lqr_locus";

/// The closed-loop response plot's name; its memory is under `egui::Id::unique` of it.
pub const RESPONSE_PLOT: &str = "closed_loop_response";

/// What a panel asks for.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// A change of the app's state.
    App(AppCommand),
    /// Something done with files, outside the state.
    File(FileAction),
}

impl From<AppCommand> for Action {
    fn from(command: AppCommand) -> Self {
        Action::App(command)
    }
}

/// Files in and out, which the app does for a panel (the file dialogs, the downloads).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileAction {
    /// Pick a measurement or a configuration to open.
    Open,
    SaveConfiguration,
    SaveTrace,
    /// A screenshot of the whole window, as PNG.
    SaveWindow,
    /// Copy a link that opens this configuration.
    CopyLink,
    /// The simulator's rig as a rig file.
    SaveRig,
}
