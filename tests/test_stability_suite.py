"""Every stiff or extreme case runs stably with sane physics or stops with the named check."""

import pytest

from studies.numerics.stability import CASES, run_case


def test_suite_has_the_cases_the_issue_asks_for():
    assert len(CASES) >= 12
    assert sum(c.expect != "stable" for c in CASES) >= 2  # refusals are exercised too


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_case_behaves_as_stated(case):
    result = run_case(case)
    assert result["ok"] and result["outcome"] in case.expect.split("|"), result["detail"]
