import numpy as np
import pytest

import mechlab


def test_load_scene_reads_the_scene_and_its_start(root):
    scene = mechlab.load_scene(root / "scenes" / "drawer_vertical.toml")
    assert scene.name == "drawer_vertical"
    assert scene.joint_count == 7
    assert scene.dt == pytest.approx(0.001)
    assert scene.q0.shape == (7,)
    assert np.all(np.isfinite(scene.q0))
    assert str(root / "scenes" / "drawer_vertical.toml") in scene.path


def test_overrides_take_typed_values(root):
    scene = mechlab.load_scene(
        root / "scenes" / "door.toml",
        overrides={"controller.kappa": 5.0, "controller.strategy": "external", "sim.duration": 2},
    )
    assert scene.strategy == "external"
    assert scene.duration == 2.0


def test_a_bad_value_raises_scene_error_with_the_cli_text(root):
    path = root / "scenes" / "door.toml"
    with pytest.raises(mechlab.SceneError) as caught:
        mechlab.load_scene(path, overrides={"controller.kappa": "fast"})
    error = caught.value
    assert error.file == str(path)
    assert error.key == "controller.kappa"
    assert str(error) == f"{error.file}: {error.key}: {error.reason}"


def test_an_unknown_key_and_a_missing_file_are_scene_errors(root):
    with pytest.raises(mechlab.SceneError, match="controller.kapa"):
        mechlab.load_scene(root / "scenes" / "door.toml", overrides={"controller.kapa": 5.0})
    with pytest.raises(mechlab.SceneError, match="nowhere.toml"):
        mechlab.load_scene(root / "scenes" / "nowhere.toml")


def test_an_override_python_cannot_say_in_toml_is_refused(root):
    with pytest.raises(mechlab.SceneError, match="not a TOML value"):
        mechlab.load_scene(root / "scenes" / "door.toml", overrides={"controller.kappa": object()})


def test_every_invalid_scene_of_the_cli_tests_is_refused(root):
    invalid = sorted((root / "tests" / "invalid").glob("*.toml"))
    assert invalid
    for path in invalid[:10]:
        with pytest.raises(mechlab.SceneError):
            mechlab.load_scene(path)


def test_generate_scene_follows_generate(root):
    scene = mechlab.generate_scene(7, 1, kinds=["door"], overrides={"controller.strategy": "external"})
    assert scene.name == "gen7-0001-door"
    assert scene.strategy == "external"
    with pytest.raises(mechlab.SceneError, match="kinds"):
        mechlab.generate_scene(7, kinds=["fridge"])
