import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from skil.features import ALL_TRACES, FeatureSpace, expand_traces, parse_strategy, strategy_label
from skil.tables import table_rows

# Table I prints 84 for F2 and 112 for F3 on 14 traces; the text gives 98 and 84 (docs/skil.md)
NOT_FROM_TEXT = {(14, "F2"): 98, (14, "F3"): 84}


@pytest.mark.parametrize("traces,strategy,printed", table_rows())
def test_feature_counts_of_table_one(traces, strategy, printed):
    expected = NOT_FROM_TEXT.get((traces, strategy), printed)
    assert FeatureSpace.parse(strategy, traces).count() == expected


def test_strategy_parsing():
    assert parse_strategy("F1+2+3") == ("F1", "F2", "F3")
    assert parse_strategy("f3+F1") == ("F1", "F3")
    assert strategy_label(parse_strategy("F2+F3")) == "F2+3"
    for bad in ("F5", "", "F1++F2", "G1"):
        with pytest.raises(ValueError):
            parse_strategy(bad)


def _brute_force(trace):
    """F1..F4 of one trace (15 samples) computed the slow, obvious way."""
    features = {"F1": list(trace)}
    mono = sum(1 for a, b in zip(trace, trace[1:]) if b > a) - sum(1 for a, b in zip(trace, trace[1:]) if b < a)
    f2 = []
    blocks = [trace[i:i + 5] for i in range(0, 15, 5)]
    f2 += [float(np.mean(b)) for b in blocks]
    f2 += [float(np.polyfit(np.arange(5), b, 1)[0]) for b in blocks]
    features["F2"] = f2 + [mono]
    features["F3"] = [float(np.mean(trace[i:i + 3])) for i in range(0, 15, 3)] + [mono]
    dft = [abs(sum(trace[t] * np.exp(-2j * np.pi * k * t / 15) for t in range(15))) for k in range(8)]
    features["F4"] = dft
    return features


def _ours(row, code, name):
    if code == "F1":
        return [row[f"{name}@{i}"] for i in range(15)]
    if code == "F2":
        return [row[f"{name}.avg3_{i}"] for i in range(3)] + [row[f"{name}.slope3_{i}"] for i in range(3)] + [row[f"{name}.mono"]]
    if code == "F3":
        return [row[f"{name}.avg5_{i}"] for i in range(5)] + [row[f"{name}.mono"]]
    return [row[f"{name}.fft{i}"] for i in range(8)]


@settings(max_examples=30, deadline=None)
@given(hnp.arrays(np.float64, (3, 15, 6), elements=st.integers(-300, 300).map(float)),
       st.sampled_from([6, 14]),
       st.lists(st.sampled_from(["F1", "F2", "F3", "F4"]), min_size=1, max_size=4, unique=True))
def test_features_match_brute_force(traces, count, codes):
    space = FeatureSpace.parse("+".join(codes), count)
    X, names = space.transform_with_names(traces)
    per_trace = {"F1": 15, "F2": 7, "F3": 6, "F4": 8}
    shared_monotonicity = {"F2", "F3"} <= set(codes)
    assert X.shape == (3, len(names)) and len(set(names)) == len(names)
    assert len(names) == count * (sum(per_trace[c] for c in codes) - shared_monotonicity)
    expanded = expand_traces(traces, count)
    for example in range(3):
        row = dict(zip(names, X[example]))
        for t, name in enumerate(ALL_TRACES[:count]):
            expected = _brute_force(expanded[example, :, t])
            for code in codes:
                np.testing.assert_allclose(_ours(row, code, name), expected[code], atol=1e-6)


def test_derived_traces():
    traces = np.zeros((1, 15, 6))
    traces[0, :, :3] = [3.0, 4.0, 12.0]
    traces[0, :, 3:] = [1.0, 2.0, 2.0]
    expanded = expand_traces(traces, 14)[0, 0]
    np.testing.assert_allclose(expanded[6:], [5, np.hypot(4, 12), np.hypot(3, 12), 13,
                                              np.hypot(1, 2), np.hypot(2, 2), np.hypot(1, 2), 3])
    with pytest.raises(ValueError):
        expand_traces(traces, 10)
