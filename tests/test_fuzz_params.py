"""Hypothesis: nothing but CondpercError escapes the parameter parser and the TOML loader."""

import dataclasses

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import condperc as cp

FIELDS = [f.name for f in dataclasses.fields(cp.Params)]

values = st.one_of(
    st.none(), st.booleans(), st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=30),
    st.sampled_from(["20 nm", "78 GPa", "1e-20 J", "3 s", "10 ohm", "nan nm", "1/0 m", "kg",
                     "-5 nm", "1e400 m", "20 nm nm", "(", "0x10", "inf", "5 degC", "12 %"]),
    st.lists(st.integers(), max_size=3),
)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(key=st.one_of(st.sampled_from(FIELDS), st.text(max_size=12)), value=values)
def test_preset_overrides_raise_only_condperc_errors(key, value):
    try:
        p = cp.preset("paper", **{key: value})
    except cp.CondpercError as exc:
        assert "\n" not in str(exc)
    except TypeError:
        # Python itself refuses keywords that are not identifiers before condperc sees them.
        assert not key.isidentifier() or key in ("name",)
    else:
        assert isinstance(p, cp.Params)


toml_values = st.one_of(
    st.integers(min_value=-(10**6), max_value=10**6).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(lambda x: repr(x).replace("nan", "nan")
                                                       .replace("inf", "inf")),
    st.text(alphabet=st.characters(blacklist_categories=["Cs"]), max_size=15).map(
        lambda s: '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'),
    st.sampled_from(["true", "[1, 2]", "{a = 1}", '"20 nm"', '"3 s"', "1979-05-27", "=", ""]),
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.function_scoped_fixture])
@given(lines=st.lists(st.tuples(st.one_of(st.sampled_from([*FIELDS, "preset"]),
                                          st.from_regex(r"[a-z_]{1,8}", fullmatch=True)),
                                toml_values), max_size=5),
       garbage=st.text(max_size=20))
def test_toml_loader_raises_only_condperc_errors(tmp_path, lines, garbage):
    path = tmp_path / "fuzz.toml"
    text = "".join(f"{k} = {v}\n" for k, v in lines)
    if garbage:
        text += garbage
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        p = cp.load_params(path)
    except cp.CondpercError as exc:
        assert "\n" not in str(exc).strip() or "TOML" in str(exc)
    else:
        assert isinstance(p, cp.Params)


def test_toml_loader_on_binary_file(tmp_path):
    path = tmp_path / "bin.toml"
    path.write_bytes(b"\xff\xfe\x00rows = 3")
    with pytest.raises(cp.InputFileError):
        cp.load_params(path)
