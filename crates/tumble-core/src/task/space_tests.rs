//! Tests of a task's input space: `[inputs] space` and its settings, `[poses]` in the task and
//! the figure, each refusal located, and the resolution a plan draws with.

use serde_json::json;

use super::*;
use crate::builtin;
use crate::error::TumbleError;

/// A gymnast task with two input joints; `inputs` and `poses` are the two tables' bodies.
fn gymnast(inputs: &str, poses: &str) -> String {
    format!(
        "name = \"t\"\nfigure = \"gymnast\"\nscore = \"depth\"\n\n[start]\nq = [0.0, 1.0, 0.0, 1.57, 0.1, -0.2, 0.0, 0.0]\n\n\
         [inputs]\n{inputs}\nknee = [0.0, 2.5]\nhip = [-2.5, 0.4]\n\n[poses]\n{poses}\n"
    )
}

/// The built-in gymnast without its key poses, so that a test's poses are the only ones.
fn bare_gymnast() -> String {
    let src = builtin::figure("gymnast").unwrap();
    let start = src.find("\n[poses]\n").expect("the gymnast has poses");
    let end = start + src[start + 1..].find("\n\n").expect("a blank line after the poses") + 1;
    format!("{}{}", &src[..start], &src[end..])
}

fn read(src: &str) -> Result<Task, TumbleError> {
    parse_task(src, "t.toml", &Resolver { figure: Some(("g.toml".into(), bare_gymnast())), ..Resolver::default() })
}

/// The error names the line holding `needle` and contains every word.
fn refused(src: &str, needle: &str, words: &[&str]) {
    let e = read(src).expect_err("refused");
    let line = src[..src.find(needle).expect("needle")].matches('\n').count() as u32 + 1;
    assert_eq!(e.location.as_ref().map(|l| l.line), Some(line), "{e}");
    for w in words {
        assert!(e.message.contains(w), "{w:?} not in {e}");
    }
}

fn flip() -> Task {
    parse_task(builtin::task("flip").unwrap(), "flip", &Resolver::default()).unwrap()
}

#[test]
fn the_default_space_is_the_papers_uniform_draw() {
    let t = flip();
    assert_eq!(t.input_space, crate::search::Choice::new("uniform"));
    assert_eq!(t.sampler_choice(None, None).unwrap(), crate::search::Choice::new("uniform"));
    let luxo = parse_task(builtin::task("luxo").unwrap(), "luxo", &Resolver::default()).unwrap();
    assert_eq!(luxo.input_space.name, "primitives");
    assert!(luxo.poses.is_empty());
}

#[test]
fn spaces_and_their_settings_read_in_inputs_order() {
    let t = read(&gymnast("space = \"local\"\nspread = { hip = 0.5 }", "")).unwrap();
    assert_eq!(t.input_space.name, "local");
    // knee takes the default: 0.5 of its range of 2.5 rad over sqrt(2), for two inputs
    assert_eq!(t.input_space.settings, json!({ "spread": [0.5 * 2.5 / 2f64.sqrt(), 0.5] }));
    let c = t.sampler_choice(None, None).unwrap();
    assert_eq!(c.settings["start"], json!([0.1, -0.2]));
    let t = read(&gymnast("space = \"adaptive\"\nspread = 0.3\nelite = 5\nbatch = 2\nsmoothing = 0.5\nmin_spread = 0.05\npatience = 3", "")).unwrap();
    assert_eq!(
        t.input_space.settings,
        json!({ "spread": 0.3, "elite": 5, "batch": 2, "smoothing": 0.5, "min_spread": 0.05, "patience": 3 })
    );
}

#[test]
fn poses_leave_out_joints_at_their_start_angles_and_override_the_figures() {
    let t = read(&gymnast("space = \"poses\"", "stand = { knee = 0.0, hip = 0.0 }\ntuck = { knee = 2.3, hip = \"-pi / 2\" }\nhalf = { knee = 1.0 }")).unwrap();
    assert_eq!(
        t.poses,
        vec![
            ("stand".to_string(), vec![0.0, 0.0]),
            ("tuck".to_string(), vec![2.3, -std::f64::consts::FRAC_PI_2]),
            ("half".to_string(), vec![1.0, -0.2]),
        ]
    );
    let c = t.sampler_choice(None, None).unwrap();
    assert_eq!(c.settings["poses"]["half"], json!([1.0, -0.2]));

    // a figure's poses, in joint-name terms; the task's of the same name wins
    let fig = bare_gymnast()
        + "\n[poses]\npike = { hip = -2.0, elbow = 1.0 }\ntuck = { knee = 2.0, hip = -2.0 }\n";
    let resolver = Resolver { figure: Some(("g.toml".into(), fig)), ..Resolver::default() };
    let src = gymnast("space = \"poses\"", "tuck = { knee = 2.3 }");
    let t = parse_task(&src, "t.toml", &resolver).unwrap();
    assert_eq!(t.poses, vec![("pike".to_string(), vec![0.1, -2.0]), ("tuck".to_string(), vec![2.3, -0.2])]);
    assert_eq!(t.figure.poses.len(), 2);
}

#[test]
fn a_bad_space_or_setting_is_refused_where_it_stands() {
    refused(&gymnast("space = \"lokal\"", ""), "space =", &["no input space named 'lokal'", "did you mean 'local'?"]);
    refused(&gymnast("space = 3", ""), "space =", &["inputs.space must be a name"]);
    refused(&gymnast("spread = 0.3", ""), "spread =", &["inputs.spread is a setting of", "not of space \"uniform\""]);
    refused(&gymnast("space = \"local\"\nelite = 3", ""), "elite =", &["space \"adaptive\""]);
    refused(&gymnast("space = \"adaptive\"\nelite = 0", ""), "elite =", &["whole number at least 1"]);
    refused(&gymnast("space = \"adaptive\"\nsmoothing = 2", ""), "smoothing =", &["from 0 to 1"]);
    refused(&gymnast("space = \"adaptive\"\npatience = 1.5", ""), "patience =", &["whole number at least 0"]);
    refused(&gymnast("space = \"local\"\npatience = 2", ""), "patience =", &["setting of space \"adaptive\""]);
    refused(&gymnast("space = \"local\"\nspread = { hipp = 0.3 }", ""), "hipp", &["'hipp' is not an input joint", "did you mean 'hip'?"]);
    refused(&gymnast("space = \"local\"\nspread = -1", ""), "spread =", &["at least 0"]);
    refused(&gymnast("sprad = 0.3", ""), "sprad", &["did you mean 'spread'?"]);
    refused(&gymnast("space = \"local\"\nhold = true", ""), "hold =", &["inputs.hold is a setting of", "space \"poses\""]);
    refused(&gymnast("space = \"poses\"\nhold = 0.5", ""), "hold =", &["inputs.hold must be true or false"]);
    let held = gymnast("space = \"poses\"\nhold = true", "a = { knee = 0.0 }\nb = { knee = 1.0 }");
    let c = read(&held).unwrap().sampler_choice(None, None).unwrap();
    assert_eq!(c.settings["hold"], json!(true));
}

#[test]
fn a_bad_pose_is_refused_where_it_stands() {
    refused(&gymnast("space = \"poses\"", "stand = { knee = 0.0 }"), "space =", &["at least 2", "got 1"]);
    refused(&gymnast("", "a = { knee = 0.0 }\nb = { elbow = 1.0 }"), "elbow", &["'elbow' is not an input joint", "knee, hip"]);
    refused(&gymnast("", "a = { knee = 2.6 }"), "knee = 2.6", &["poses.a.knee = 2.6 is outside its input range [0, 2.5]"]);
    refused(&gymnast("", "a = { knee = \"pie\" }"), "pie", &["poses.a.knee"]);
    // a figure's pose outside the task's range is clipped to it (a task may narrow the range)
    let fig = bare_gymnast() + "\n[poses]\ndeep = { knee = 2.55 }\n";
    let resolver = Resolver { figure: Some(("g.toml".into(), fig.clone())), ..Resolver::default() };
    let src = gymnast("space = \"poses\"", "a = { knee = 0.0 }");
    let t = parse_task(&src, "t.toml", &resolver).unwrap();
    assert_eq!(t.poses[0], ("deep".to_string(), vec![2.5, -0.2]));
    // the task may replace it
    let src = gymnast("space = \"poses\"", "a = { knee = 0.0 }\ndeep = { knee = 2.4 }");
    assert_eq!(parse_task(&src, "t.toml", &resolver).unwrap().poses[0].1, vec![2.4, -0.2]);
    // a figure's pose is checked against the figure
    let bad = bare_gymnast() + "\n[poses]\nx = { kne = 1.0 }\n";
    let e = crate::model::parse_figure(&bad, "g.toml").unwrap_err();
    assert!(e.message.contains("'kne' is not a joint") && e.message.contains("did you mean 'knee'?"), "{e}");
    let bad = bare_gymnast() + "\n[poses]\nx = { knee = 3.0 }\n";
    let e = crate::model::parse_figure(&bad, "g.toml").unwrap_err();
    assert!(e.message.contains("outside the joint's limits"), "{e}");
    // a discrete task has no poses
    let luxo = builtin::task("luxo").unwrap().to_string() + "\n[poses]\na = { a = 1.0 }\n";
    assert!(parse_task(&luxo, "t.toml", &Resolver::default()).unwrap_err().message.contains("continuous"));
}

#[test]
fn a_plan_may_draw_from_another_space_with_settings_by_joint() {
    let t = read(&gymnast("", "")).unwrap();
    let c = t
        .sampler_choice(Some("poses"), Some(&json!({ "poses": { "a": { "hip": -1.0 }, "b": [2.0, 0.0] } })))
        .unwrap();
    assert_eq!(c.settings, json!({ "poses": { "a": [0.1, -1.0], "b": [2.0, 0.0] } }));
    let c = t.sampler_choice(Some("adaptive"), Some(&json!({ "min_spread": { "knee": 0.1 } }))).unwrap();
    // the hip left out takes 0.4 of its default spread, 0.5 of its range of 2.9 rad over sqrt(2)
    assert_eq!(c.settings, json!({ "min_spread": [0.1, 0.4 * (0.5 * 2.9 / 2f64.sqrt())], "start": [0.1, -0.2] }));
    let e = t.sampler_choice(Some("local"), Some(&json!({ "spread": { "neck": 0.1 } }))).unwrap_err();
    assert!(e.contains("'neck' is not an input joint"), "{e}");
    // the task's own settings go with its own space only
    let t = read(&gymnast("space = \"local\"\nspread = 0.3", "")).unwrap();
    assert_eq!(t.sampler_choice(Some("adaptive"), None).unwrap().settings.get("spread"), None);
    assert_eq!(t.sampler_choice(None, Some(&json!({ "spread": 0.1 }))).unwrap().settings["spread"], json!(0.1));
}

#[test]
fn a_plan_records_the_space_it_drew_from() {
    let t = flip();
    for (space, settings) in [
        ("local", json!({ "spread": 0.5 })),
        ("adaptive", json!({})),
        ("poses", json!({ "poses": { "a": { "waist": -2.0 }, "b": { "waist": 2.0 } } })),
    ] {
        let opts = PlanOptions {
            seconds: 2.0,
            seed: 5,
            trials: Some(300),
            time_limit: None,
            max_steps: None,
            trace: false,
            max_nodes: None,
            planner: None,
            planner_settings: None,
            space: Some(space.into()),
            space_settings: Some(settings),
        };
        let r = plan(&t, ExprEvaluator::new(&t), &opts, &mut crate::search::Control::new()).unwrap();
        let s = r.planner.sampler.unwrap();
        assert_eq!(s.name, space);
        if space == "poses" {
            assert_eq!(s.settings["poses"], json!({ "a": [-2.0], "b": [2.0] }));
        } else {
            assert_eq!(s.settings["start"], json!([0.0]));
        }
    }
    let opts = PlanOptions { seconds: 2.0, seed: 5, trials: Some(10), time_limit: None, max_steps: None, trace: false, max_nodes: None, planner: None, planner_settings: None, space: Some("lokal".into()), space_settings: None };
    let e = plan(&t, ExprEvaluator::new(&t), &opts, &mut crate::search::Control::new()).unwrap_err();
    assert!(e.message.contains("did you mean \"local\"?"), "{e}");
}
