import json

import pytest

from skil.spec import ProblemSpec, SpecError, builtin_spec


def test_figure9_specification():
    spec = builtin_spec("figure9")
    assert spec.roots == ("behaviour", "part_status")
    assert spec.enabled_by("behaviour", "failure") == ("failure_type",)
    assert spec.enabled_by("failure_type", "collision") == ("collision_type",)
    assert spec.attributes["collision_type"] == ("part", "tool", "front")


def test_decompose_labels():
    spec = builtin_spec("approach_grasp")
    values = spec.decompose(["normal", "fr_collision", "obstruction"])
    assert values["behaviour"].tolist() == ["normal", "failure", "failure"]
    assert values["failure_type"].tolist() == [None, "collision", "obstruction"]
    assert values["collision_type"].tolist() == [None, "front", None]
    with pytest.raises(SpecError, match="unknown_label"):
        spec.decompose(["unknown_label"])


@pytest.mark.parametrize("broken,message", [
    ({"roots": ["nope"]}, "unknown attribute 'nope'"),
    ({"enabling": [["a", "zz", ["b"]]]}, "'zz' is not a value of 'a'"),
    ({"enabling": [["a", "x", ["c"]]]}, "unknown attribute 'c'"),
    ({"labels": {"l": {"a": "q"}}}, "'q' is not a value of 'a'"),
])
def test_inconsistent_specifications(tmp_path, broken, message):
    data = {"attributes": {"a": ["x", "y"], "b": ["p"]}, "roots": ["a"]}
    data.update(broken)
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(data))
    with pytest.raises(SpecError, match=message) as caught:
        ProblemSpec.load(path)
    assert str(path) in str(caught.value)


def test_unreadable_and_unknown(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text("{not json")
    with pytest.raises(SpecError, match="bad.json"):
        ProblemSpec.load(path)
    with pytest.raises(SpecError, match="known"):
        builtin_spec("no_such_problem")
