import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from skil.interpolation import interpolate, qualitative_signature


def _similar(a, b):
    """Figure 7 by hand: same sign of the average, same signs of the slopes between groups of three."""
    def description(trace):
        groups = [np.mean(trace[i:i + 3]) for i in range(0, 15, 3)]
        return [np.sign(np.mean(trace))] + [np.sign(y - x) for x, y in zip(groups, groups[1:])]
    return description(a) == description(b)


def test_signature_of_figure7_shape():
    trace = np.array([1, 2, 3, 4, 5, 6, 7, 8, 9, 5, 4, 3, 1, 0, -1], dtype=float)
    assert qualitative_signature(trace[None, :, None])[0, 0].tolist() == [1, 1, 1, -1, -1]


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 7).flatmap(lambda n: st.tuples(
    hnp.arrays(np.float64, (n, 15, 6), elements=st.integers(-3, 3).map(float)),
    st.lists(st.sampled_from(["a", "b"]), min_size=n, max_size=n))))
def test_interpolation_against_brute_force(case):
    traces, labels = case
    labels = np.array(labels, dtype=object)
    result = interpolate(traces, labels)
    expected = []
    for i in range(len(traces)):
        for j in range(i + 1, len(traces)):
            if labels[i] != labels[j]:
                continue
            similar = [_similar(traces[i, :, t], traces[j, :, t]) for t in range(6)]
            if not any(similar):
                continue
            new = traces[i].copy()
            for t in range(6):
                if similar[t]:
                    new[:, t] = (traces[i, :, t] + traces[j, :, t]) / 2
            expected.append((i, j, new))
    assert result.parents.tolist() == [[i, j] for i, j, _ in expected]
    assert result.labels.tolist() == [labels[i] for i, _, _ in expected]
    for generated, (_, _, new) in zip(result.traces, expected):
        np.testing.assert_allclose(generated, new)


def test_several_attributes_must_all_agree():
    traces = np.ones((3, 15, 6))
    result = interpolate(traces, {"a": np.array(["x", "x", "x"], dtype=object), "b": np.array(["p", "q", "p"], dtype=object)})
    assert result.parents.tolist() == [[0, 2]]
    assert result.labels["b"].tolist() == ["p"]


def test_real_data_expansion(lp1, lp4):
    # one example per unordered pair of neighbours; the seed reports 90 and 146 (docs/skil.md)
    assert len(interpolate(lp1.traces, lp1.single_labels()).traces) == 249
    assert len(interpolate(lp4.traces, lp4.single_labels()).traces) == 402
