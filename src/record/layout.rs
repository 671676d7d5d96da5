//! The recording's layout (a Rerun blueprint): the 3D views and the events on
//! the left, the plots on the right, time at the end. Every plot shows the whole
//! run: the viewer's own default for a run longer than a minute is a window of
//! 30 s around the time cursor, so each view's time axis is set to all of it.

use rerun::blueprint::components::{PanelState, PlayState};
use rerun::blueprint::{
    Blueprint, BlueprintActivation, BlueprintPanel, Horizontal, SelectionPanel, Spatial3DView, Tabs, TextLogView,
    TimePanel, TimeSeriesView, Vertical,
};
use rerun::external::re_sdk_types::blueprint::archetypes::TimeAxis;
use rerun::external::re_sdk_types::datatypes::TimeRange;
use rerun::log::{Chunk, LogMsg, RowId};
use rerun::{RecordingStream, RecordingStreamBuilder, RecordingStreamError, StoreKind, TimePoint, Timeline};

use super::{EVENTS, SIM_TIME, scene};
use crate::robot::RobotModel;

/// The blueprint's own timeline, as the Rerun SDK logs blueprints.
const BLUEPRINT_TIMELINE: &str = "blueprint";

/// The layout as the SDK builds it: the 3D views (the arm as it looks, and its collision shapes) and
/// the events on the left, the plots on the right, time at the end.
fn blueprint<const N: usize>(robot: &RobotModel<N>) -> Blueprint {
    let plot = |name: &str, origin: &str| TimeSeriesView::new(name).with_origin(origin).into();
    let (visuals, collisions) = scene::shape_entities(robot);
    let world_without = |hidden: &[rerun::EntityPath]| {
        let rules = hidden.iter().map(|path| format!("- {path}"));
        std::iter::once("+ /world/**".to_string())
            .chain(rules)
            .collect::<Vec<_>>()
    };
    let views = Tabs::new([
        Spatial3DView::new("arm and mechanism")
            .with_origin("/world")
            .with_contents(world_without(&collisions))
            .into(),
        Spatial3DView::new("collision shapes")
            .with_origin("/world")
            .with_contents(world_without(&visuals))
            .into(),
    ]);
    let left = Vertical::new([views.into(), TextLogView::new("events").with_origin(EVENTS).into()])
        .with_row_shares([5.0, 1.0]);
    let joints = Tabs::new([
        plot("q [rad]", "/plots/q"),
        plot("q_v [rad]", "/plots/q_v"),
        plot("commanded torque [N m]", "/plots/tau"),
        plot("task error per priority level", "/plots/task_error"),
    ]);
    let right = Vertical::new([
        plot("f_perp: force across the true tangent [N]", "/plots/f_perp"),
        plot("force along d [N]", "/plots/f_along_d"),
        plot("opening [m or rad]", "/plots/opening"),
        joints.into(),
    ]);
    Blueprint::new(Horizontal::new([left.into(), right.into()]).with_column_shares([3.0, 2.0]))
        .with_auto_views(false)
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
        .with_time_panel(
            TimePanel::new()
                .with_state(PanelState::Collapsed)
                .with_timeline(SIM_TIME)
                .with_play_state(PlayState::Following),
        )
}

/// Sends the layout to `stream`: the blueprint as the SDK builds it, with a time
/// axis over the whole run for every view (the viewer reads it for plots only).
pub fn send<const N: usize>(stream: &RecordingStream, robot: &RobotModel<N>) -> Result<(), RecordingStreamError> {
    let (memory, storage) = RecordingStreamBuilder::new("mechlab").memory()?;
    blueprint(robot).send(
        &memory,
        BlueprintActivation {
            make_active: true,
            make_default: true,
        },
    )?;
    let mut messages = Vec::new();
    let mut activation = None;
    // Taking the messages flushes the stream first.
    for message in storage.take() {
        match message {
            LogMsg::BlueprintActivationCommand(command) => activation = Some(command),
            other if other.store_id().kind() == StoreKind::Blueprint => messages.push(other),
            _ => {}
        }
    }
    let Some(activation) = activation else {
        return Ok(());
    };
    let views: Vec<String> = messages
        .iter()
        .filter_map(|message| match message {
            LogMsg::ArrowMsg(_, arrow) => Chunk::from_arrow_msg(arrow).ok(),
            _ => None,
        })
        .map(|chunk| chunk.entity_path().to_string())
        .filter(|path| path.trim_start_matches('/').split('/').collect::<Vec<_>>().len() == 2)
        .filter(|path| path.trim_start_matches('/').starts_with("view/"))
        .collect();
    let time = TimePoint::from([(Timeline::new_sequence(BLUEPRINT_TIMELINE), 0)]);
    let axis = TimeAxis::new().with_view_range(TimeRange::EVERYTHING);
    for view in views {
        let chunk = Chunk::builder(format!("{view}/TimeAxis"))
            .with_archetype(RowId::new(), time.clone(), &axis)
            .build()?;
        let arrow = chunk.to_arrow_msg()?;
        messages.push(LogMsg::ArrowMsg(activation.blueprint_id.clone(), arrow));
    }
    stream.send_blueprint(messages, activation);
    Ok(())
}
