"""Figures and terrains: the built-ins, loading files, and refusing broken files in one line.

Every refusal must be a ``tumble.FigureError`` (or ``TerrainError``), which is a
``tumble.TumbleError`` and a ``ValueError``, with a one-line message ``file:line:col: what``.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

import tumble

DOCS = Path(__file__).resolve().parents[1] / "docs"


# --------------------------------------------------------------------------------------------
# The built-in figures
# --------------------------------------------------------------------------------------------


def test_builtin_figure_names():
    assert tumble.builtin_names("figures") == ["acrobot", "acrobot-pinned", "luxo", "gymnast"]


def test_acrobot_names(acrobot):
    assert acrobot.name == "acrobot"
    assert acrobot.coord_names == ["x", "y", "theta", "waist"]
    assert acrobot.nq == 4
    assert acrobot.joint_names == ["waist"]
    assert acrobot.point_names == ["foot", "joint", "head"]
    assert acrobot.contact_names == ["foot", "joint", "head"]
    assert acrobot.pinned is None


def test_acrobot_to_dict_is_the_papers_figure_7(acrobot):
    d = acrobot.to_dict()
    assert d["name"] == "acrobot"
    assert d["coord_names"] == ["x", "y", "theta", "waist"]
    assert d["pinned"] is None
    assert d["body"] == "leg", "the body link is the root link unless the file names one"
    assert tumble.load_figure("gymnast").to_dict()["body"] == "trunk"
    assert [link["name"] for link in d["links"]] == ["leg", "body"]
    for link in d["links"]:
        assert link["mass"] == 10.0
        assert link["length"] == 1.0
        assert link["com"] == (0.5, 0.0)
        assert link["inertia"] == pytest.approx(10.0 / 12.0, rel=1e-15)
    assert d["links"][0]["parent_joint"] is None
    assert d["links"][1]["parent_joint"] == 0
    (j,) = d["joints"]
    assert j["name"] == "waist"
    assert (j["parent"], j["child"], j["coord"]) == (0, 1, 3)
    assert j["at"] == (1.0, 0.0)
    assert (j["kp"], j["kd"]) == (200.0, 20.0)
    assert j["torque_limit"] is None and j["limits"] is None
    pts = {p["name"]: p for p in d["points"]}
    assert pts["foot"] == {"name": "foot", "link": 0, "at": (0.0, 0.0), "contact": True}
    assert pts["joint"] == {"name": "joint", "link": 1, "at": (0.0, 0.0), "contact": True}
    assert pts["head"] == {"name": "head", "link": 1, "at": (1.0, 0.0), "contact": True}


def test_pinned_acrobot(pinned):
    assert pinned.name == "acrobot-pinned"
    assert pinned.coord_names == ["theta", "waist"]
    assert pinned.nq == 2
    assert pinned.pinned == (0.0, 0.0)
    assert pinned.point_names == ["foot", "joint", "head"]
    assert pinned.contact_names == []  # it swings in the air
    d = pinned.to_dict()
    assert d["pinned"] == (0.0, 0.0)
    assert d["coord_names"] == ["theta", "waist"]
    assert d["joints"][0]["coord"] == 1
    for link in d["links"]:
        assert (link["mass"], link["length"], link["com"]) == (10.0, 1.0, (0.5, 0.0))
        assert link["inertia"] == pytest.approx(10.0 / 12.0, rel=1e-15)


def test_builtin_source_is_carried(acrobot):
    # a motion file carries the figure's source, so it must be the whole TOML text
    assert 'name = "acrobot"' in acrobot.source
    assert "[[link]]" in acrobot.source


# --------------------------------------------------------------------------------------------
# Loading files
# --------------------------------------------------------------------------------------------

THREE = """\
name = "three"
description = "a free three-link chain"

[root]
link = "leg"

[[link]]
name = "leg"
length = 1.0
mass = 10.0

[[link]]
name = "body"
length = 0.8
mass = 12.0
com = [0.3, 0.05]
inertia = 0.7

[[link]]
name = "arm"
length = 0.6
mass = 3.0

[[joint]]
name = "waist"
parent = "leg"
child = "body"
kp = 100.0
kd = 10.0
torque_limit = 150.0
limits = [-2.5, 2.5]

[[joint]]
name = "shoulder"
parent = "body"
child = "arm"
at = [0.8, 0.0]

[[point]]
name = "foot"
link = "leg"
at = 0.0
contact = true

[[point]]
name = "hand"
link = "arm"
at = [0.6, 0.0]
contact = true

[[point]]
name = "chest"
link = "body"
at = [0.5, 0.1]
"""


def test_load_figure_from_a_path(write_toml):
    path = write_toml(THREE, "three.toml")
    for arg in (path, str(path)):
        f = tumble.load_figure(arg)
        assert f.name == "three"
        assert f.description == "a free three-link chain"
        assert f.coord_names == ["x", "y", "theta", "waist", "shoulder"]
        assert f.point_names == ["foot", "hand", "chest"]
        assert f.contact_names == ["foot", "hand"]  # contact defaults to false
        assert f.source == THREE


def test_figure_defaults_and_given_values(write_toml):
    d = tumble.load_figure(write_toml(THREE)).to_dict()
    leg, body, arm = d["links"]
    # defaults: centre of mass at the midpoint, inertia of a thin rod m l^2 / 12 about it
    assert leg["com"] == (0.5, 0.0)
    assert leg["inertia"] == pytest.approx(10.0 * 1.0**2 / 12.0, rel=1e-15)
    assert arm["com"] == (0.3, 0.0)
    assert arm["inertia"] == pytest.approx(3.0 * 0.36 / 12.0, rel=1e-15)
    # given values are kept
    assert body["com"] == (0.3, 0.05)
    assert body["inertia"] == 0.7
    waist, shoulder = d["joints"]
    # the hinge defaults to the parent's distal end; gains default to 0
    assert waist["at"] == (1.0, 0.0)
    assert (waist["kp"], waist["kd"], waist["torque_limit"], waist["limits"]) == (100.0, 10.0, 150.0, (-2.5, 2.5))
    assert shoulder["at"] == (0.8, 0.0)
    assert (shoulder["kp"], shoulder["kd"], shoulder["torque_limit"], shoulder["limits"]) == (0.0, 0.0, None, None)
    pts = {p["name"]: p for p in d["points"]}
    assert pts["chest"]["at"] == (0.5, 0.1)
    assert pts["chest"]["contact"] is False


def test_integer_values_are_read_as_numbers(write_toml):
    src = THREE.replace("mass = 10.0", "mass = 10").replace("length = 1.0", "length = 1")
    leg = tumble.load_figure(write_toml(src)).to_dict()["links"][0]
    assert (leg["mass"], leg["length"]) == (10.0, 1.0)


def test_pinned_root_with_a_pin(write_toml):
    src = THREE.replace('[root]\nlink = "leg"\n', '[root]\nlink = "leg"\nkind = "pinned"\npin = [1.5, -0.25]\n')
    f = tumble.load_figure(write_toml(src))
    assert f.pinned == (1.5, -0.25)
    assert f.coord_names == ["theta", "waist", "shoulder"]
    # the root point sits at the pin whatever theta is
    sim = tumble.Simulator(f)
    m = sim.measure([0.7, 0.0, 0.0], [0.0, 0.0, 0.0])
    np.testing.assert_allclose(m.points["foot"][0, :2], [1.5, -0.25], atol=1e-15)


def test_coordinates_follow_the_tree_breadth_first_not_the_file_order(write_toml):
    # Links and joints listed children-first; the root is named. The core orders links
    # parents-first (breadth first from the root) and gives the joints coordinates in that order.
    src = """\
name = "tree"
[root]
link = "pelvis"
[[link]]
name = "shin"
length = 0.5
mass = 2.0
[[link]]
name = "thigh"
length = 0.5
mass = 4.0
[[link]]
name = "pelvis"
length = 0.2
mass = 10.0
[[link]]
name = "torso"
length = 0.6
mass = 20.0
[[joint]]
name = "knee"
parent = "thigh"
child = "shin"
[[joint]]
name = "hip"
parent = "pelvis"
child = "thigh"
at = 0.0
[[joint]]
name = "back"
parent = "pelvis"
child = "torso"
"""
    f = tumble.load_figure(write_toml(src))
    d = f.to_dict()
    assert [link["name"] for link in d["links"]] == ["pelvis", "thigh", "torso", "shin"]
    assert f.joint_names == ["hip", "back", "knee"]
    assert f.coord_names == ["x", "y", "theta", "hip", "back", "knee"]
    assert [(j["name"], j["parent"], j["child"], j["coord"]) for j in d["joints"]] == [
        ("hip", 0, 1, 3),
        ("back", 0, 2, 4),
        ("knee", 1, 3, 5),
    ]


def test_the_three_link_example_in_docs_figures_md_loads(write_toml):
    text = (DOCS / "figures.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```toml\n(.*?)```", text, flags=re.S)
    examples = [b for b in blocks if "[[link]]" in b and b.count("[[link]]") == 3]
    assert examples, "docs/figures.md must show a three-link figure in a ```toml block"
    f = tumble.load_figure(write_toml(examples[0], "doc.toml"))
    assert f.nq == 5
    assert len(f.joint_names) == 2


def test_unknown_name_lists_the_builtins():
    with pytest.raises(tumble.FigureError) as ei:
        tumble.load_figure("robot")
    msg = str(ei.value)
    assert "robot" in msg
    assert "acrobot" in msg and "acrobot-pinned" in msg
    assert "\n" not in msg


def test_missing_file_is_refused(tmp_path):
    path = tmp_path / "nowhere.toml"
    with pytest.raises(tumble.FigureError) as ei:
        tumble.load_figure(path)
    assert str(path) in str(ei.value)


# --------------------------------------------------------------------------------------------
# Broken figure files: one line naming the file, the line and what is wrong
# --------------------------------------------------------------------------------------------

BASE = """\
# a two-link figure that the cases below break one way each
name = "two"

[[link]]
name = "leg"
length = 1.0
mass = 10.0

[[link]]
name = "body"
length = 1.0
mass = 10.0

[[joint]]
name = "waist"
parent = "leg"
child = "body"
kp = 200.0
kd = 20.0

[[point]]
name = "head"
link = "body"
at = 1.0
contact = true
"""

BODY = 'name = "body"\nlength = 1.0\nmass = 10.0\n'
EXTRA_LINK = '\n[[link]]  # arm\nname = "arm"\nlength = 1.0\nmass = 1.0\n'
CYCLE = """
[[link]]  # link a
name = "a"
length = 1.0
mass = 1.0

[[link]]
name = "b"
length = 1.0
mass = 1.0

[[joint]]
name = "ab"
parent = "a"
child = "b"

[[joint]]
name = "ba"
parent = "b"
child = "a"
"""

# (id, file text, a string on the line the error must name, words the message must contain)
BROKEN = [
    ("negative mass", BASE.replace("mass = 10.0", "mass = -1", 1), "mass = -1", ["leg", "mass", "positive"]),
    ("zero mass", BASE.replace("mass = 10.0", "mass = 0.0", 1), "mass = 0.0", ["mass", "positive"]),
    ("infinite mass", BASE.replace("mass = 10.0", "mass = inf", 1), "mass = inf", ["mass", "positive"]),
    ("zero length", BASE.replace(BODY, BODY.replace("length = 1.0", "length = 0.0")), "length = 0.0", ["body", "length", "positive"]),
    ("zero inertia", BASE.replace("mass = 10.0\n", "mass = 10.0\ninertia = 0.0\n", 1), "inertia = 0.0", ["inertia", "positive"]),
    ("missing parent", BASE.replace('parent = "leg"', 'parent = "torso"'), 'parent = "torso"', ["torso", "not a link"]),
    ("missing child", BASE.replace('child = "body"', 'child = "arm"'), 'child = "arm"', ["arm", "not a link"]),
    ("point on a missing link", BASE.replace('link = "body"', 'link = "arm"'), 'link = "arm"', ["arm", "not a link"]),
    ("duplicate link name", BASE.replace('name = "body"', 'name = "leg"  # again'), "# again", ["duplicate", "leg"]),
    ("point named like a joint", BASE.replace('name = "head"', 'name = "waist"'), 'name = "waist"\nlink', ["duplicate", "waist"]),
    ("missing field", BASE.replace("[[link]]\n" + BODY, "[[link]]  # no mass\n" + BODY.replace("mass = 10.0\n", "")), "# no mass", ["missing", "mass"]),
    ("unknown field", BASE.replace("mass = 10.0", "mas = 10.0", 1), "mas = 10.0", ["unknown", "mas"]),
    ("unknown top-level field", BASE.replace('name = "two"', 'name = "two"\ngravity = 9.81'), "gravity = 9.81", ["unknown", "gravity"]),
    ("wrong type", BASE.replace("mass = 10.0", 'mass = "ten"', 1), 'mass = "ten"', ["invalid type"]),
    ("unattached link", BASE + EXTRA_LINK, "# arm", ["arm", "not attached"]),
    ("cycle", BASE + CYCLE, "# link a", ["'a'", "cycle"]),
    ("own parent", BASE.replace('parent = "leg"', 'parent = "body"'), 'child = "body"', ["own parent"]),
    ("root as child", BASE.replace('child = "body"', 'child = "leg"').replace('parent = "leg"', 'parent = "body"'), 'child = "leg"', ["root", "cannot be a child"]),
    ("two parent joints", BASE + '\n[[joint]]\nname = "j2"\nparent = "leg"\nchild = "body"  # twice\n', "# twice", ["body", "already has a parent"]),
    ("reserved point name", BASE.replace('name = "head"', 'name = "com"'), 'name = "com"', ["com", "reserved"]),
    ("reserved joint name", BASE.replace('name = "waist"', 'name = "theta"'), 'name = "theta"', ["theta", "reserved"]),
    ("bad name characters", BASE.replace('name = "head"', 'name = "my head"'), 'name = "my head"', ["my head", "letters"]),
    ("zero torque limit", BASE.replace("kd = 20.0", "kd = 20.0\ntorque_limit = 0.0"), "torque_limit = 0.0", ["torque_limit", "positive"]),
    ("negative torque limit", BASE.replace("kd = 20.0", "kd = 20.0\ntorque_limit = -5.0"), "torque_limit = -5.0", ["torque_limit", "positive"]),
    ("negative kp", BASE.replace("kp = 200.0", "kp = -1.0"), "kp = -1.0", ["kp", "zero or more"]),
    ("limits reversed", BASE.replace("kd = 20.0", "kd = 20.0\nlimits = [1.0, -1.0]"), "limits = [1.0, -1.0]", ["limits", "low < high"]),
    ("limits equal", BASE.replace("kd = 20.0", "kd = 20.0\nlimits = [0.5, 0.5]"), "limits = [0.5, 0.5]", ["limits", "low < high"]),
    ("bad root kind", BASE + '\n[root]\nkind = "fixed"\n', 'kind = "fixed"', ["kind", "free", "pinned"]),
    ("root link missing", BASE + '\n[root]\nlink = "arm"\n', 'link = "arm"', ["root link", "arm"]),
    ("bad TOML syntax", BASE.replace("mass = 10.0", "mass = = 10.0", 1), "mass = = 10.0", ["expected"]),
    ("unclosed string", BASE.replace('name = "head"', 'name = "head'), 'name = "head', ["invalid basic string"]),
]


@pytest.mark.parametrize("text, needle, words", [c[1:] for c in BROKEN], ids=[c[0] for c in BROKEN])
def test_broken_figure_is_refused_in_one_line(write_toml, line_of, text, needle, words):
    path = write_toml(text, "broken.toml")
    line = _line_of_block(text, needle) if "\n" in needle else line_of(text, needle)
    with pytest.raises(tumble.FigureError) as ei:
        tumble.load_figure(path)
    e = ei.value
    assert isinstance(e, tumble.TumbleError)
    assert isinstance(e, ValueError)
    msg = str(e)
    assert "\n" not in msg
    assert re.match(rf"{re.escape(str(path))}:{line}:\d+: ", msg), f"want {path}:{line}:col: ..., got {msg!r}"
    for w in words:
        assert w.lower() in msg.lower(), f"{w!r} not in {msg!r}"


def _line_of_block(text: str, block: str) -> int:
    """Line number of the first line of a multi-line block that occurs once in text."""
    assert text.count(block) == 1
    return text[: text.index(block)].count("\n") + 1


def test_figure_without_links_is_refused(write_toml):
    path = write_toml('name = "nothing"\n')
    with pytest.raises(tumble.FigureError, match=r"at least one \[\[link\]\]") as ei:
        tumble.load_figure(path)
    assert str(path) in str(ei.value)


def test_builtin_label_names_a_builtin_in_errors():
    # the label a built-in carries in messages; a broken source under it must show it
    with pytest.raises(tumble.FigureError, match=r"^<builtin figure x>:"):
        tumble.Figure.from_toml("name = 1", "<builtin figure x>")


def test_non_finite_pin_is_refused(write_toml):
    with pytest.raises(tumble.FigureError, match="pin"):
        tumble.load_figure(write_toml(BASE + '\n[root]\nkind = "pinned"\npin = [nan, 0.0]\n'))


def test_negative_limit_spring_is_refused(write_toml):
    with pytest.raises(tumble.FigureError, match="stiffness"):
        tumble.load_figure(write_toml(BASE + "\n[limit_spring]\nstiffness = -1.0\ndamping = 50.0\n"))


# --------------------------------------------------------------------------------------------
# Terrains
# --------------------------------------------------------------------------------------------


def test_builtin_flat_terrain():
    assert "flat" in tumble.builtin_names("terrains")
    for t in (tumble.load_terrain("flat"), tumble.load_terrain(None), tumble.load_terrain()):
        assert t.name == "flat"
        for x in (-100.0, 0.0, 3.7, 1e6):
            assert t.height(x) == 0.0
        assert t.ground == {
            "stiffness": 1e5,
            "damping": 1000.0,
            "tangential_stiffness": 5e4,
            "tangential_damping": 700.0,
            "friction": 1.0,
        }


STEPS = """\
# a step up, a slope, a pit
name = "steps"
description = "step, slope, pit"
points = [
  [0.0, 0.0],
  [1.0, 0.0],
  [1.0, 0.5],
  [2.0, 0.5],
  [3.0, 1.5],
  [4.0, 1.5],
  [4.0, -10.0],
  [5.0, -10.0],
  [5.0, 1.5],
]

[ground]
friction = 0.5
"""


def test_terrain_file_heights(write_toml):
    t = tumble.load_terrain(write_toml(STEPS, "steps.toml"))
    assert t.name == "steps"
    assert t.description == "step, slope, pit"
    assert t.points[:3] == [(0.0, 0.0), (1.0, 0.0), (1.0, 0.5)]
    want = {
        -50.0: 0.0,  # level extension to the left
        0.0: 0.0,
        0.5: 0.0,
        1.5: 0.5,  # on the step
        2.0: 0.5,
        2.5: 1.0,  # half way up the slope
        2.25: 0.75,
        3.5: 1.5,
        4.5: -10.0,  # in the pit
        6.0: 1.5,  # level extension to the right
        1e6: 1.5,
    }
    for x, h in want.items():
        assert t.height(x) == pytest.approx(h, abs=1e-12), x
    # at a wall, the highest surface point above x
    assert t.height(1.0) == 0.5
    assert t.height(5.0) == 1.5


def test_terrain_ground_material_defaults_and_overrides(write_toml):
    t = tumble.load_terrain(write_toml(STEPS))
    assert t.ground["friction"] == 0.5
    assert t.ground["stiffness"] == 1e5
    assert t.ground["damping"] == 1000.0
    assert t.ground["tangential_stiffness"] == 5e4
    assert t.ground["tangential_damping"] == 700.0
    src = 'name = "g"\npoints = [[0.0, 0.2]]\n[ground]\nstiffness = 2e5\ndamping = 10.0\ntangential_stiffness = 1.0\ntangential_damping = 2.0\nfriction = 0.0\n'
    t = tumble.load_terrain(write_toml(src))
    assert t.ground == {"stiffness": 2e5, "damping": 10.0, "tangential_stiffness": 1.0, "tangential_damping": 2.0, "friction": 0.0}
    assert t.height(-3.0) == t.height(3.0) == 0.2


def test_the_terrain_example_in_docs_terrains_md_loads(write_toml):
    text = (DOCS / "terrains.md").read_text(encoding="utf-8")
    blocks = [b for b in re.findall(r"```toml\n(.*?)```", text, flags=re.S) if "points" in b]
    assert blocks, "docs/terrains.md must show a terrain in a ```toml block"
    for b in blocks:
        t = tumble.load_terrain(write_toml(b, "doc.toml"))
        assert len(t.points) >= 1


def _terrain_error(write_toml, text):
    path = write_toml(text, "bad_terrain.toml")
    with pytest.raises(tumble.TerrainError) as ei:
        tumble.load_terrain(path)
    e = ei.value
    assert isinstance(e, tumble.TumbleError) and isinstance(e, ValueError)
    msg = str(e)
    assert "\n" not in msg
    assert str(path) in msg
    return msg


def test_terrain_x_going_back_names_the_line(write_toml, line_of):
    # the points on one line, below a comment, so the line is unambiguous
    text = '# x must never decrease\nname = "back"\npoints = [[0.0, 0.0], [2.0, 0.0], [1.0, 0.0]]\n'
    msg = _terrain_error(write_toml, text)
    assert re.search(rf":{line_of(text, 'points =')}:\d+: ", msg), msg
    assert "goes back" in msg and "point 2" in msg


def test_terrain_three_points_at_one_x_are_refused(write_toml):
    msg = _terrain_error(write_toml, 'name = "w"\npoints = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.5], [1.0, 1.0]]\n')
    assert ":2:" in msg and "wall is two points" in msg


@pytest.mark.parametrize(
    "text, words",
    [
        ('name = "e"\npoints = []\n', ["at least one point"]),
        ('name = "n"\npoints = [[0.0, nan]]\n', ["not finite"]),
        ('name = "k"\npoints = [[0.0, 0.0]]\n[ground]\nstiffness = -1.0\n', ["stiffness", "zero or more"]),
        ('name = "f"\npoints = [[0.0, 0.0]]\n[ground]\nfriction = -0.1\n', ["friction", "zero or more"]),
        ('name = "u"\npoints = [[0.0, 0.0]]\n[ground]\nfrction = 1.0\n', [":4:", "unknown field", "frction"]),
        ('points = [[0.0, 0.0]]\n', ["missing field", "name"]),
        ('name = "s"\npoints = [[0.0, 0.0]\n', [":2:", "unclosed array"]),
    ],
    ids=["empty", "nan", "negative stiffness", "negative friction", "typo", "no name", "syntax"],
)
def test_broken_terrain_is_refused_in_one_line(write_toml, text, words):
    msg = _terrain_error(write_toml, text)
    for w in words:
        assert w in msg, f"{w!r} not in {msg!r}"


def test_unknown_terrain_lists_the_builtins():
    with pytest.raises(tumble.TerrainError, match=r"moon.*built-ins: .*flat"):
        tumble.load_terrain("moon")


def test_negative_ground_damping_is_refused(write_toml):
    with pytest.raises(tumble.TerrainError, match="damping"):
        tumble.load_terrain(write_toml('name = "d"\npoints = [[0.0, 0.0]]\n[ground]\ndamping = -5.0\n'))


def test_terrain_from_points():
    t = tumble.Terrain.from_points("ramp", [(0.0, 0.0), (2.0, 1.0)], friction=0.3)
    assert t.height(1.0) == pytest.approx(0.5)
    assert t.height(-1.0) == 0.0 and t.height(9.0) == 1.0
    assert t.ground["friction"] == 0.3
    with pytest.raises(tumble.TerrainError, match="goes back"):
        tumble.Terrain.from_points("bad", [(0.0, 0.0), (-1.0, 0.0)])
    assert math.isclose(tumble.Terrain.flat(0.25).height(-7.0), 0.25)
