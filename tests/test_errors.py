"""The error family: every error is a CondpercError and the built-in a user would catch."""

import pickle

import pytest

import condperc as cp


@pytest.mark.parametrize("error, builtin", [
    (cp.ParameterError, ValueError),
    (cp.InputFileError, ValueError),
    (cp.NetlistError, ValueError),
    (cp.IllPosedFitError, ValueError),
    (cp.ConvergenceError, RuntimeError),
    (cp.BackendUnavailableError, ImportError),
])
def test_each_error_is_a_condperc_error_and_its_builtin(error, builtin):
    with pytest.raises(builtin, match="the message"):
        raise error("the message")
    with pytest.raises(cp.CondpercError):
        raise error("the message")


def test_a_missing_backend_is_caught_as_an_import_error_and_survives_pickling():
    # what a process pool does with an exception raised in a worker
    exc = cp.BackendUnavailableError("PySpice is not installed: pip install 'condperc[spice]'")
    back = pickle.loads(pickle.dumps(exc))
    assert isinstance(back, ImportError) and str(back) == str(exc)
    assert exc.msg == str(exc)


def test_options_given_by_position_still_work_and_warn():
    # format_si's digits became keyword-only (docs/api-conventions.md, section 9)
    from condperc.units import format_si

    with pytest.warns(DeprecationWarning, match=r"format_si\(\) with digits by position"):
        assert format_si(4.42e-12, "N", 3) == "4.42 pN"
    assert format_si(4.42e-12, "N", digits=3) == "4.42 pN"
    with pytest.raises(TypeError, match="takes 2 positional arguments"):
        format_si(1.0, "N", 3, 4)
