"""Scenes load from built-ins, files and text; edits re-check them; bad ones raise
`SceneError` naming the file and the field."""
import pytest

import pour


@pytest.mark.parametrize("name", pour.Scene.built_in_names())
def test_every_built_in_scene_loads(name):
    s = pour.Scene.built_in(name)
    assert s.name == name
    assert s.particles > 0 and s.duration_s > 0 and s.fps > 0
    assert s.preset in ("paper", "water", "wine", "water-wcsph")
    assert s.frame_count == int(s.duration_s * s.fps + 1e-6)


def test_a_scene_file_loads_as_its_built_in(scenes_dir):
    from_file = pour.Scene.from_file(scenes_dir / "cube.toml")
    built_in = pour.Scene.built_in("cube")
    assert (from_file.name, from_file.particles, from_file.duration_s) == (
        built_in.name,
        built_in.particles,
        built_in.duration_s,
    )
    text = (scenes_dir / "glass.toml").read_text()
    assert pour.Scene.from_toml(text).name == "glass"


def test_a_bad_value_raises_scene_error_naming_the_field():
    with pytest.raises(pour.SceneError) as e:
        pour.Scene.from_toml("duration_s = -1")
    assert "<python>: field `duration_s`" in str(e.value), e.value
    with pytest.raises(pour.SceneError) as e:
        pour.Scene.from_toml("duration_s = -1", file="mine.toml")
    assert "mine.toml" in str(e.value)
    assert isinstance(e.value, pour.PourError)


def test_a_bad_file_raises_scene_error_naming_the_file_and_the_field(tmp_path, scenes_dir):
    text = (scenes_dir / "cube.toml").read_text().replace("width_m = 0.5", "width_m = -0.5")
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(pour.SceneError) as e:
        pour.Scene.from_file(path)
    assert str(path) in str(e.value) and "vessel.width_m" in str(e.value), e.value


def test_a_syntax_error_is_a_scene_error_with_the_line(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("name = \"x\"\nduration_s = \n")
    with pytest.raises(pour.SceneError) as e:
        pour.Scene.from_file(str(path))
    assert str(path) in str(e.value) and "line 2" in str(e.value), e.value


def test_a_missing_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError) as e:
        pour.Scene.from_file(tmp_path / "none.toml")
    assert e.value.filename == str(tmp_path / "none.toml")


def test_an_unknown_built_in_is_a_scene_error_listing_the_built_ins():
    with pytest.raises(pour.SceneError, match="the built-ins are glass, bowl, cube, trapezoid"):
        pour.Scene.built_in("teapot")


def test_edits_apply_as_the_cli_overrides_and_bad_ones_change_nothing():
    s = pour.Scene.built_in("cube")
    s.particles = 300
    s.preset = "water"
    s.duration_s = 0.2
    s.fps = 10
    assert (s.particles, s.preset, s.duration_s, s.fps, s.frame_count) == (300, "water", 0.2, 10, 2)
    # The edits stay applied together: a later one does not undo an earlier one.
    s.preset = "paper"
    assert (s.particles, s.preset) == (300, "paper")
    for attr, value, field in [
        ("particles", 0, "field `particles`"),
        ("preset", "honey", "field `preset`"),
        ("duration_s", -1.0, "field `duration_s`"),
        ("fps", 0.0, "field `fps`"),
    ]:
        with pytest.raises(pour.SceneError) as e:
            setattr(s, attr, value)
        assert field in str(e.value), e.value
    assert (s.particles, s.preset, s.duration_s, s.fps) == (300, "paper", 0.2, 10)


def test_the_resolved_scene_reads_as_json():
    import json

    s = pour.Scene.built_in("glass")
    s.particles = 500
    d = json.loads(s.to_json())
    assert d["name"] == "glass" and sum(src["count"] for src in d["sources"]) == 500
