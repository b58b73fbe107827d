//! The layout a recording opens on (rerun's blueprint, sent into the `.rrd` with the data):
//! the grasp happening in the world as the main view, what the hand sensed beside it.
//!
//! ```text
//! ┌──────────────────────────────┬───────────────────────────┐
//! │ world: object, hand, contacts│ camera frame + features    │
//! │ and force arrows, the planned├──────┬──────┬─────────────┤
//! │ contacts and cones           │ pad 1│ pad 2│ pad 3       │
//! │                              ├──────┴──────┴─────────────┤
//! ├──────────────────────────────┤ tabs: matcher f1..f3,     │
//! │ contact forces, drift, phase │ coding f1..f3, summary    │
//! │ over time                    │                           │
//! └──────────────────────────────┴───────────────────────────┘
//! ```

use rerun::blueprint::{
    Blueprint, BlueprintActivation, ContainerLike, Horizontal, Spatial2DView, Tabs,
    TextDocumentView, TimeSeriesView, Vertical,
};

use super::FINGER_PATHS;

/// The default layout of a trial recording.
pub fn trial_blueprint() -> Blueprint {
    let world: ContainerLike = Spatial2DView::new("World: the grasp")
        .with_origin("/")
        .with_contents(["+ /world/**", "+ /planner/executed/**"])
        .into();
    let plots: ContainerLike = TimeSeriesView::new("Contact forces, drift and phase")
        .with_origin("/trial")
        .with_contents([
            "+ /trial/contact_force_n/**",
            "+ /trial/drift_mm",
            "+ /trial/drift_deg",
            "+ /trial/phase",
        ])
        .into();
    let camera: ContainerLike = Spatial2DView::new("Camera frame and features")
        .with_origin("/camera")
        .into();
    let pads: Vec<ContainerLike> = FINGER_PATHS
        .iter()
        .map(|f| {
            Spatial2DView::new(format!("Tactile pad {f}"))
                .with_origin(format!("/tactile/{f}"))
                .into()
        })
        .collect();
    let mut tabs: Vec<ContainerLike> = Vec::new();
    for f in FINGER_PATHS {
        tabs.push(
            Spatial2DView::new(format!("Matcher {f}"))
                .with_origin(format!("/matcher/{f}"))
                .into(),
        );
    }
    for f in FINGER_PATHS {
        tabs.push(
            Spatial2DView::new(format!("Coding {f}"))
                .with_origin(format!("/coding/{f}"))
                .into(),
        );
    }
    tabs.push(
        TextDocumentView::new("Summary")
            .with_origin("/trial/summary")
            .into(),
    );
    let left: ContainerLike = Vertical::new([world, plots])
        .with_row_shares([3.0, 1.0])
        .into();
    let right: ContainerLike =
        Vertical::new([camera, Horizontal::new(pads).into(), Tabs::new(tabs).into()]).into();
    Blueprint::new(Horizontal::new([left, right]).with_column_shares([3.0, 2.0]))
}

/// How the recording's blueprint is activated: as the default layout and the active one,
/// so a viewer opening the file shows it at once (a user's own layout changes stay theirs
/// until they reset it).
pub fn activation() -> BlueprintActivation {
    BlueprintActivation {
        make_active: true,
        make_default: true,
    }
}
