//! Golden tests of the rendered diagnostics for malformed demonstrations. The fixtures are loaded
//! by relative paths, so the reports do not depend on where the repository is.

use std::path::Path;

use apo::observe::load;

fn render(fixture: &str) -> String {
    let path = Path::new("tests/fixtures/observe").join(fixture);
    let error = match load(&path) {
        Ok(_) => panic!("{fixture} loaded, but it is malformed"),
        Err(error) => error,
    };
    let mut rendered = String::new();
    miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
        .with_width(100)
        .render_report(&mut rendered, &error)
        .expect("rendering into a String cannot fail");
    rendered
}

macro_rules! golden {
    ($($test:ident: $fixture:literal,)*) => {$(
        #[test]
        fn $test() {
            insta::assert_snapshot!(stringify!($test), render($fixture));
        }
    )*};
}

golden! {
    toml_syntax: "toml_syntax.toml",
    missing_key: "missing_key.toml",
    missing_model_key: "missing_model_key.toml",
    unknown_key: "unknown_key.toml",
    unknown_object_key: "unknown_object_key.toml",
    unknown_units: "unknown_units.toml",
    bad_tolerance: "bad_tolerance.toml",
    unknown_object: "unknown_object.toml",
    same_object: "same_object.toml",
    both_pose_sources: "both_pose_sources.toml",
    no_pose_source: "no_pose_source.toml",
    extra_object: "extra_object.toml",
    bad_fixed_pose: "bad_fixed_pose.toml",
    non_unit_fixed_pose: "non_unit_fixed_pose.toml",
    body_without_motive: "body_without_motive.toml",
    missing_model: "missing_model.toml",
    non_mesh_model: "non_mesh_model.toml",
    missing_trajectory: "missing_trajectory.toml",
    trajectory_nan: "traj_nan.toml",
    trajectory_zero_quaternion: "traj_zero_quaternion.toml",
    trajectory_empty: "traj_empty.toml",
    trajectory_wrong_header: "traj_wrong_header.toml",
    trajectory_missing_cell: "traj_missing_cell.toml",
    trajectory_not_a_number: "traj_not_a_number.toml",
    trajectory_time_order: "traj_time_order.toml",
    frame_count_mismatch: "frame_count.toml",
    motive_no_body: "motive_no_body.toml",
    motive_all_occluded: "motive_occluded.toml",
    motive_euler_rotations: "motive_euler.toml",
    pose_list_bad_number: "bad_number.pose.list",
    pose_list_short: "short.pose.list",
    pose_list_long: "long.pose.list",
    pose_list_short_line: "short_line.pose.list",
    pose_list_bad_flag: "bad_flag.pose.list",
    pose_list_zero_axis: "zero_axis.pose.list",
    pose_list_three_models: "three_models.pose.list",
    pose_list_missing_model: "missing_model.pose.list",
}
