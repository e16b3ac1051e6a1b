"""transport.coupling.verify: every one-way case passes and reports the Check keys."""

import json

import pytest

from transport.coupling.verify import COUPLING_CASES, run_coupling_cases


def test_all_cases_pass_with_json_keys():
    checks = run_coupling_cases()
    assert [c.case for c in checks] == list(COUPLING_CASES)
    for c in checks:
        d = json.loads(json.dumps(c.to_dict()))
        assert {"case", "measured", "expected", "tolerance", "ok"} <= set(d)
        assert c.ok, c
        # measured far inside the tolerance (terminal states are fixed points of the drag update;
        # the spin-down lags by ~dt/tau_r = 0.25 %)
        assert abs(c.measured / c.expected - 1) < 0.5 * c.tolerance


def test_unknown_case_is_named():
    with pytest.raises(ValueError, match="terminal_re_7"):
        run_coupling_cases(["terminal_re_7"])
