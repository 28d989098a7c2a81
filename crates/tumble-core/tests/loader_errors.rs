//! Malformed figure, task and motion-input files: each gives one line naming the file, the
//! line and column where they apply, and what was expected; never a panic.

use tumble_core::builtin;
use tumble_core::error::{ErrorKind, TumbleError};
use tumble_core::model::parse_figure;
use tumble_core::search::Input;
use tumble_core::task::{parse_inputs, parse_task, Resolver, Task};

const ACROBOT: &str = include_str!("../../../figures/acrobot.toml");
const FLIP: &str = include_str!("../../../tasks/flip.toml");
const LUXO: &str = include_str!("../../../tasks/luxo.toml");

/// Replace `old` (which must occur) by `new` in `src`.
fn edit(src: &str, old: &str, new: &str) -> String {
    assert!(src.contains(old), "{old:?} not in the source");
    src.replacen(old, new, 1)
}

/// 1-based line of the first occurrence of `needle`.
fn line_of(src: &str, needle: &str) -> u32 {
    let at = src.find(needle).unwrap_or_else(|| panic!("{needle:?} not in the source"));
    src[..at].matches('\n').count() as u32 + 1
}

/// The error is one line `file:line:col: message` with the line of `needle` and every word.
fn assert_located(e: &TumbleError, file: &str, src: &str, needle: &str, words: &[&str]) {
    let text = e.to_string();
    assert!(!text.contains('\n'), "{text}");
    let line = line_of(src, needle);
    assert!(text.starts_with(&format!("{file}:{line}:")), "expected line {line} ({needle:?}): {text}");
    for w in words {
        assert!(text.contains(w), "{w:?} not in {text}");
    }
}

fn figure_err(src: &str) -> TumbleError {
    let e = parse_figure(src, "fig.toml").expect_err("the figure should be refused");
    assert_eq!(e.kind, ErrorKind::Figure);
    e
}

fn task_err(src: &str) -> TumbleError {
    let e = parse_task(src, "task.toml", &Resolver::default()).expect_err("the task should be refused");
    assert_eq!(e.kind, ErrorKind::Task);
    e
}

fn task(src: &str, name: &str) -> Task {
    parse_task(src, name, &Resolver::default()).unwrap()
}

#[test]
fn figure_toml_syntax_errors_name_the_line() {
    let src = edit(ACROBOT, "mass = 10.0\ncom = 0.5\ninertia", "mass = 10.0 10\ncom = 0.5\ninertia");
    assert_located(&figure_err(&src), "fig.toml", &src, "mass = 10.0 10", &[]);
    let src = edit(ACROBOT, "[[joint]]", "[[joint]");
    assert_located(&figure_err(&src), "fig.toml", &src, "[[joint]", &[]);
}

#[test]
fn figure_wrong_types_say_what_was_expected() {
    let src = edit(ACROBOT, "mass = 10.0", "mass = \"ten\"");
    assert_located(&figure_err(&src), "fig.toml", &src, "mass = \"ten\"", &["invalid type", "expected f64"]);
    let src = edit(ACROBOT, "com = 0.5", "com = \"middle\"");
    assert_located(&figure_err(&src), "fig.toml", &src, "com = \"middle\"", &["a distance along the link (a number) or a position [x, y]"]);
    let src = edit(ACROBOT, "com = 0.5", "com = [0.5, 0.0, 1.0]");
    assert_located(&figure_err(&src), "fig.toml", &src, "com = [0.5, 0.0, 1.0]", &["invalid length 3", "two numbers"]);
    let src = edit(ACROBOT, "contact = true", "contact = 1");
    assert_located(&figure_err(&src), "fig.toml", &src, "contact = 1", &["invalid type", "bool"]);
}

#[test]
fn figure_missing_and_unknown_fields_get_did_you_mean() {
    let src = edit(ACROBOT, "mass = 10.0", "mas = 10.0");
    assert_located(&figure_err(&src), "fig.toml", &src, "mas = 10.0", &["unknown field `mas` (did you mean `mass`?)"]);
    let src = edit(ACROBOT, "length = 1.0\nmass", "lenght = 1.0\nmass");
    assert_located(&figure_err(&src), "fig.toml", &src, "lenght", &["(did you mean `length`?)"]);
    // nothing close: no suggestion, the allowed names are listed
    let src = edit(ACROBOT, "kd = 20.0", "kd = 20.0\nspring = 3.0");
    let e = figure_err(&src);
    assert_located(&e, "fig.toml", &src, "spring = 3.0", &["unknown field `spring`", "expected one of"]);
    assert!(!e.message.contains("did you mean"), "{e}");
    let src = edit(ACROBOT, "name = \"foot\"\n", "");
    assert!(figure_err(&src).message.contains("missing field `name`"));
}

#[test]
fn figure_non_positive_masses_lengths_and_inertias_are_refused() {
    for (old, new, words) in [
        ("mass = 10.0", "mass = -10.0", "mass must be positive"),
        ("mass = 10.0", "mass = 0.0", "mass must be positive"),
        ("length = 1.0", "length = 0", "length must be positive"),
        ("length = 1.0", "length = -1", "length must be positive"),
        ("inertia = 0.8333333333333334", "inertia = 0.0", "inertia must be positive"),
        ("inertia = 0.8333333333333334", "inertia = -1e-9", "inertia must be positive"),
    ] {
        let src = edit(ACROBOT, old, new);
        assert_located(&figure_err(&src), "fig.toml", &src, new, &["link 'leg'", words]);
    }
    // a default inertia that overflows is refused, not carried as infinity
    let src = edit(&edit(ACROBOT, "mass = 10.0", "mass = 1e300"), "inertia = 0.8333333333333334\n", "");
    let src = edit(&src, "length = 1.0", "length = 1e300");
    assert!(figure_err(&src).message.contains("default inertia"));
}

#[test]
fn figure_nan_and_infinities_are_refused_wherever_numbers_are_read() {
    for (old, new) in [
        ("mass = 10.0", "mass = nan"),
        ("mass = 10.0", "mass = inf"),
        ("length = 1.0", "length = +inf"),
        ("com = 0.5", "com = nan"),
        ("com = 0.5", "com = [0.5, -inf]"),
        ("inertia = 0.8333333333333334", "inertia = nan"),
        ("at = 1.0", "at = inf"),
        ("kp = 200.0", "kp = nan"),
        ("kd = 20.0", "kd = inf"),
        ("kd = 20.0", "kd = 20.0\ntorque_limit = nan"),
        ("kd = 20.0", "kd = 20.0\nlimits = [-1.0, nan]"),
        ("at = 0.0\ncontact", "at = -nan\ncontact"),
        ("kind = \"free\"", "kind = \"pinned\"\npin = [0.0, inf]"),
    ] {
        let src = edit(ACROBOT, old, new);
        let e = figure_err(&src);
        let needle = new.lines().find(|l| l.contains("nan") || l.contains("inf")).unwrap();
        assert_located(&e, "fig.toml", &src, needle, &[]);
        assert!(e.message.contains("finite"), "{new}: {e}");
    }
    let src = edit(ACROBOT, "[root]", "[limit_spring]\nstiffness = nan\ndamping = 1.0\n\n[root]");
    assert_located(&figure_err(&src), "fig.toml", &src, "stiffness = nan", &["limit_spring: stiffness"]);
}

#[test]
fn figure_with_absurd_numbers_of_links_or_points_is_refused_with_the_limit() {
    let link = "\n[[link]]\nname = \"l\"\nlength = 1.0\nmass = 1.0\n";
    let mut src = ACROBOT.to_string();
    for i in 0..100 {
        src.push_str(&link.replace("\"l\"", &format!("\"l{i}\"")));
    }
    let e = figure_err(&src);
    assert!(e.message.contains("at most 64 links, got 102"), "{e}");
    // at the 65th link's table
    assert_eq!(e.location.unwrap().line, line_of(&src, "name = \"l62\"") - 1, "{e}");
    let mut src = ACROBOT.to_string();
    for i in 0..300 {
        src.push_str(&format!("\n[[point]]\nname = \"p{i}\"\nlink = \"leg\"\nat = 0.5\n"));
    }
    assert!(figure_err(&src).message.contains("at most 256 points, got 303"));
    // a million links: refused by size or count, quickly, without a panic
    let huge = link.repeat(1_000_000);
    let e = figure_err(&format!("{ACROBOT}{huge}"));
    assert!(e.message.contains("limit"), "{e}");
}

#[test]
fn figure_body_must_name_a_link() {
    let src = edit(ACROBOT, "[root]", "body = \"torso\"\n\n[root]");
    assert_located(&figure_err(&src), "fig.toml", &src, "body = \"torso\"", &["body", "'torso' is not a link"]);
    let fig = parse_figure(&edit(ACROBOT, "[root]", "body = \"body\"\n\n[root]"), "fig.toml").unwrap();
    assert_eq!(fig.links[fig.body].name, "body");
    assert_eq!(parse_figure(ACROBOT, "fig.toml").unwrap().body, 0, "the root link by default");
}

#[test]
fn figure_names_of_task_language_functions_and_variables_are_reserved() {
    for name in ["sin", "true", "KE", "PE", "and", "L"] {
        let src = edit(ACROBOT, "name = \"waist\"", &format!("name = \"{name}\""));
        let e = figure_err(&src);
        assert!(e.message.contains("reserved"), "{name}: {e}");
    }
}

#[test]
fn task_toml_syntax_errors_and_wrong_types_name_the_line() {
    let src = edit(FLIP, "kp = 200.0", "kp = 200.0.0");
    assert_located(&task_err(&src), "task.toml", &src, "kp = 200.0.0", &[]);
    let src = edit(FLIP, "stage = 0.2", "stage = \"fast\"");
    assert_located(&task_err(&src), "task.toml", &src, "stage = \"fast\"", &["invalid type", "expected f64"]);
    let src = edit(FLIP, "q = [0.0, 0.0, \"pi / 2\", 0.0]", "q = [0.0, 0.0, true, 0.0]");
    assert_located(&task_err(&src), "task.toml", &src, "q = [0.0, 0.0, true", &["a number or a constant expression"]);
    let src = edit(FLIP, "waist = [-2.5, 2.5]", "waist = [-2.5, 2.5, 3.0]");
    assert_located(&task_err(&src), "task.toml", &src, "waist = [-2.5", &["invalid length 3"]);
    let src = edit(FLIP, "depth_max = 20", "depth_max = -1");
    assert_located(&task_err(&src), "task.toml", &src, "depth_max = -1", &[]);
    let src = edit(FLIP, "depth_max = 20", "depth_max = 99999999999999999999");
    assert_located(&task_err(&src), "task.toml", &src, "depth_max = 9999", &[]);
}

#[test]
fn task_missing_and_unknown_fields_get_did_you_mean() {
    let src = edit(FLIP, "duration = 20.0", "duraton = 20.0");
    assert_located(&task_err(&src), "task.toml", &src, "duraton", &["unknown field `duraton` (did you mean `duration`?)"]);
    let src = edit(FLIP, "v_retry = -4.0", "v_rety = -4.0");
    assert_located(&task_err(&src), "task.toml", &src, "v_rety", &["(did you mean `v_retry`?)"]);
    let src = edit(FLIP, "[servo]", "[servos]");
    assert_located(&task_err(&src), "task.toml", &src, "[servos]", &["(did you mean `servo`?)"]);
    let src = edit(FLIP, "score = \"-10 * abs(cm_offset) + depth\"\n", "");
    assert!(task_err(&src).message.contains("missing field `score`"));
    // a figure name that is close to a built-in one
    let src = edit(FLIP, "figure = \"acrobot\"", "figure = \"acrobat\"");
    assert_located(&task_err(&src), "task.toml", &src, "figure = \"acrobat\"", &["no built-in figure 'acrobat' (did you mean 'acrobot'?)"]);
}

#[test]
fn task_non_positive_and_non_finite_numbers_are_refused() {
    for (old, new, words) in [
        ("kp = 200.0", "kp = 0.0", "servo.kp must be positive"),
        ("kd = 20.0", "kd = -20.0", "servo.kd must be positive"),
        ("kp = 200.0", "kp = nan", "servo.kp must be positive"),
        ("stage = 0.2", "stage = 0", "search.stage must be positive"),
        ("stage = 0.2", "stage = -inf", "search.stage must be positive"),
        ("duration = 20.0", "duration = 0.0", "duration must be positive"),
        ("duration = 20.0", "duration = inf", "duration must be positive"),
        ("v_retry = -4.0", "v_retry = -inf", "v_retry must be finite"),
        ("waist = [-2.5, 2.5]", "waist = [nan, 2.5]", "inputs.waist must be [low, high], finite"),
        ("waist = [-2.5, 2.5]", "waist = [2.5, -2.5]", "low <= high"),
        ("q = [0.0, 0.0, \"pi / 2\", 0.0]", "q = [0.0, nan, \"pi / 2\", 0.0]", "must be finite"),
        ("q = [0.0, 0.0, \"pi / 2\", 0.0]", "q = [0.0, 0.0, \"1 / 0\", 0.0]", "expected a constant number"),
        ("q = [0.0, 0.0, \"pi / 2\", 0.0]", "q = [0.0, 0.0, \"pi / 2\", 0.0]\nqd = [inf, 0, 0, 0]", "start.qd[0] (x) must be finite"),
    ] {
        let src = edit(FLIP, old, new);
        let needle = new.lines().last().unwrap();
        assert_located(&task_err(&src), "task.toml", &src, needle, &[words]);
    }
}

#[test]
fn task_absurd_sizes_are_refused_with_a_clear_limit() {
    for (old, new, words) in [
        ("stage = 0.2", "stage = 1e9", "longer than the limit of 60 s"),
        ("stage = 0.2", "stage = 59.0", "the limit is 1000000 steps"),
        ("duration = 20.0", "duration = 1e12", "longer than the limit of 3600 s"),
        ("duration = 20.0", "duration = 3000.0", "the limit is 100000 stages"),
        ("depth_max = 20", "depth_max = 4000000000", "at most 10000"),
    ] {
        // stages of 0.02 s (when not the case's own) on steps of 10 us
        let src = edit(FLIP, old, new).replace("stage = 0.2\n", "stage = 0.02\n") + "\n[sim]\ndt = 1e-5\n";
        let needle = new.lines().next().unwrap();
        assert_located(&task_err(&src), "task.toml", &src, needle, &[words]);
    }
    for dt in ["0", "0.0", "1e9", "1e-9", "-0.001", "nan"] {
        let src = format!("{FLIP}\n[sim]\ndt = {dt}\n");
        let e = task_err(&src);
        assert_located(&e, "task.toml", &src, &format!("dt = {dt}"), &["sim.dt"]);
    }
    // the stage count of the default 10 s duration is checked too
    let src = edit(&edit(FLIP, "duration = 20.0\n", ""), "stage = 0.2", "stage = 0.00001") + "\n[sim]\ndt = 1e-5\n";
    assert!(task_err(&src).message.contains("the limit is 100000 stages"));
}

#[test]
fn task_with_ten_million_primitives_is_refused_without_building_them() {
    let one = "\n[[primitive]]\nname = \"p\"\nphases = [{ duration = 0.1, targets = { hip = 1.0 } }]\n";
    // more than the limit of primitives (their names repeat: the count is checked first)
    let many = format!("{LUXO}{}", one.repeat(10_001));
    let e = task_err(&many);
    assert!(e.message.contains("at most 10000 primitives"), "{e}");
    // ten million: refused by the size of the source, before parsing
    let e = task_err(&format!("{LUXO}{}", one.repeat(10_000_000 / 100)).repeat(100));
    assert!(e.message.contains("the limit is 8388608 bytes"), "{e}");
    // too many phases, a primitive too long, a window too wide
    let phases = format!("phases = [{}]", vec!["{ duration = 0.1, targets = { hip = 1.0 } }"; 101].join(", "));
    let src = format!("{LUXO}\n[[primitive]]\nname = \"long\"\n{phases}\n");
    assert!(task_err(&src).message.contains("101 phases; the limit is 100"));
    let src = format!("{LUXO}\n[[primitive]]\nname = \"slow\"\nphases = [{{ duration = 40.0, targets = {{}} }}, {{ duration = 40.0, targets = {{}} }}]\n");
    assert!(task_err(&src).message.contains("primitive 'slow' lasts 80 s"));
    let src = edit(LUXO, "depth_max = 4 ", "depth_max = 40 ");
    assert_located(&task_err(&src), "task.toml", &src, "commit = \"best\"  ", &["leaves; the limit is 1e6"]);
}

#[test]
fn task_figure_and_terrain_files_that_are_not_regular_files_are_refused() {
    let src = edit(FLIP, "figure = \"acrobot\"", "figure = \"/dev/zero\"");
    assert_located(&task_err(&src), "task.toml", &src, "figure = \"/dev/zero\"", &["not a regular file"]);
    let src = edit(FLIP, "terrain = \"flat\"", "terrain = \"/\"");
    assert_located(&task_err(&src), "task.toml", &src, "terrain = \"/\"", &["not a regular file"]);
}

#[test]
fn a_broken_builtin_figure_name_names_the_figure_file() {
    let r = Resolver { figure: Some(("mine.toml".into(), edit(ACROBOT, "mass = 10.0", "mass = -1.0"))), ..Resolver::default() };
    let e = parse_task(FLIP, "task.toml", &r).unwrap_err();
    assert!(e.to_string().starts_with("mine.toml:30:8: link 'leg': mass must be positive"), "{e}");
}

fn inputs_err(t: &Task, json: &str) -> TumbleError {
    let e = parse_inputs(t, json, "plan.json").expect_err("the inputs should be refused");
    assert_eq!(e.kind, ErrorKind::Motion);
    assert!(!e.to_string().contains('\n'), "{e}");
    e
}

#[test]
fn inputs_parse_for_continuous_and_discrete_tasks() {
    let flip = task(FLIP, "flip");
    let got = parse_inputs(&flip, "[{\"targets\": [1.5]}, {\"targets\": [-2]}]", "plan.json").unwrap();
    assert_eq!(got, vec![Input::Targets(vec![1.5]), Input::Targets(vec![-2.0])]);
    assert_eq!(parse_inputs(&flip, " [ ] ", "plan.json").unwrap(), vec![]);
    let luxo = task(LUXO, "luxo");
    let got = parse_inputs(&luxo, "[{\"primitive\": 0}, {\"primitive\": 4}]", "plan.json").unwrap();
    assert_eq!(got, vec![Input::Primitive(0), Input::Primitive(4)]);
    // the format plans write round-trips
    let json = serde_json::to_string(&got).unwrap();
    assert_eq!(parse_inputs(&luxo, &json, "plan.json").unwrap(), got);
}

#[test]
fn inputs_json_syntax_errors_give_file_line_and_column() {
    let flip = task(FLIP, "flip");
    let e = inputs_err(&flip, "[\n  {\"targets\": [1.5]},\n  {\"targets\": [1.5,]}\n]");
    assert_eq!(e.to_string(), "plan.json:3:20: trailing comma");
    let e = inputs_err(&flip, "[{\"targets\": [NaN]}]");
    assert!(e.to_string().starts_with("plan.json:1:15: expected value"), "{e}");
    let e = inputs_err(&flip, "[{\"targets\": [1e999]}]");
    assert!(e.to_string().starts_with("plan.json:1:"), "{e}");
    assert!(e.message.contains("number out of range"), "{e}");
    let e = inputs_err(&flip, "[{\"targets\": [1.5]}] x");
    assert!(e.message.contains("trailing characters"), "{e}");
    let e = inputs_err(&flip, "");
    assert!(e.message.contains("EOF"), "{e}");
    // deep nesting is an error, not a stack overflow
    let deep = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
    assert!(inputs_err(&flip, &deep).location.is_some());
}

#[test]
fn inputs_of_the_wrong_length_kind_or_index_are_refused() {
    let flip = task(FLIP, "flip");
    let e = inputs_err(&flip, "[{\"targets\": [1.5]}, {\"targets\": [1.5, 2.0]}]");
    assert!(e.to_string().starts_with("plan.json:1:"), "{e}");
    assert!(e.message.contains("input 1: expected 1 targets (waist), got 2"), "{e}");
    let e = inputs_err(&flip, "[{\"targets\": []}]");
    assert!(e.message.contains("input 0: expected 1 targets (waist), got 0"), "{e}");
    let e = inputs_err(&flip, "[{\"primitive\": 0}]");
    assert!(e.message.contains("input 0: this task takes target inputs"), "{e}");
    let e = inputs_err(&flip, "[{\"targtes\": [1.0]}]");
    assert!(e.message.contains("unknown field `targtes` (did you mean `targets`?)"), "{e}");
    let e = inputs_err(&flip, "[{}]");
    assert!(e.message.contains("input 0: an empty object"), "{e}");
    let e = inputs_err(&flip, "[{\"targets\": [1.0], \"primitive\": 1}]");
    assert!(e.message.contains("one field"), "{e}");
    let e = inputs_err(&flip, "[{\"targets\": [\"a\"]}]");
    assert!(e.message.contains("invalid type: string \"a\", expected f64"), "{e}");
    let e = inputs_err(&flip, "{\"targets\": [1.0]}");
    assert!(e.message.contains("expected an array of inputs"), "{e}");
    let luxo = task(LUXO, "luxo");
    let e = inputs_err(&luxo, "[{\"primitive\": 0},\n {\"primitive\": 5}]");
    assert!(e.to_string().starts_with("plan.json:2:"), "{e}");
    assert!(e.message.contains("input 1: primitive 5 does not exist (the task has 5, numbered from 0)"), "{e}");
    let e = inputs_err(&luxo, "[{\"primitive\": -1}]");
    assert!(e.message.contains("invalid value: integer `-1`"), "{e}");
    let e = inputs_err(&luxo, "[{\"primitive\": 1e300}]");
    assert!(e.message.contains("invalid type: floating point"), "{e}");
    let e = inputs_err(&luxo, "[{\"targets\": [1.0, 2.0]}]");
    assert!(e.message.contains("this task takes primitive inputs"), "{e}");
}

#[test]
fn absurdly_many_inputs_are_refused_with_the_limit() {
    let luxo = task(LUXO, "luxo");
    let json = format!("[{}]", vec!["{\"primitive\":1}"; 100_001].join(","));
    let e = inputs_err(&luxo, &json);
    assert!(e.message.contains("more than 100000 inputs"), "{e}");
    let ok = format!("[{}]", vec!["{\"primitive\":1}"; 100_000].join(","));
    assert_eq!(parse_inputs(&luxo, &ok, "plan.json").unwrap().len(), 100_000);
}

#[test]
fn every_builtin_task_still_loads() {
    // a task on a MuJoCo model (figure = "mjcf:...") needs the Python importer: tests/test_tasks.py
    for (name, src) in builtin::TASKS.iter().filter(|(_, s)| !s.contains("figure = \"mjcf:")) {
        task(src, name);
    }
}
