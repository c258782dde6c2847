import pytest

from deixis.errors import InputError
from deixis.io.structured import load_structured, parse_structured, read_text


def test_json_and_yaml_by_suffix(tmp_path):
    (tmp_path / "a.json").write_text('{"fx": 615.0, "n": [1, 2]}')
    (tmp_path / "a.yaml").write_text("fx: 615.0\nn: [1, 2]\n")
    assert load_structured(tmp_path / "a.json", "camera file") == {"fx": 615.0, "n": [1, 2]}
    assert load_structured(tmp_path / "a.yaml", "camera file") == {"fx": 615.0, "n": [1, 2]}


@pytest.mark.parametrize(("name", "content", "message"), [
    ("missing.json", None, "camera file .*missing.json does not exist"),
    ("bad.json", '{"fx": 615.0,\n "fy": }', r"camera file .*bad.json line 2: not valid JSON"),
    ("bad.yaml", "fx: [1, 2\nfy: 3\n", r"camera file .*bad.yaml line \d+: not valid YAML"),
    ("empty.json", "  \n", "camera file .*empty.json is empty"),
])
def test_errors_name_the_file_and_line(tmp_path, name, content, message):
    if content is not None:
        (tmp_path / name).write_text(content)
    with pytest.raises(InputError, match=message):
        load_structured(tmp_path / name, "camera file")


def test_folder_and_non_utf8(tmp_path):
    with pytest.raises(InputError, match="is a directory; expected a file"):
        read_text(tmp_path, "scene file")
    (tmp_path / "x.json").write_bytes(b'{"a": "\xff"}')
    with pytest.raises(InputError, match=r"is not UTF-8 text \(byte 7\)"):
        read_text(tmp_path / "x.json", "scene file")
    (tmp_path / "e.yaml").write_text("")
    assert read_text(tmp_path / "e.yaml", "pipeline config", allow_empty=True) == ""


def test_unknown_format():
    with pytest.raises(InputError, match="format must be one of"):
        parse_structured("{}", "x", "toml")


def test_alias_bombs_and_deep_nesting_are_refused_quickly():
    from deixis.io.structured import MAX_DEPTH, json_loads, yaml_document

    bomb = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
        for p, c in zip("abcdefgh", "bcdefghi", strict=True))
    with pytest.raises(InputError, match=r"f\.yaml line \d+: YAML aliases expand"):
        yaml_document(bomb, "f.yaml")
    assert yaml_document("a: &a [1, 2]\nb: *a\n", "ok")[0] == {"a": [1, 2], "b": [1, 2]}  # plain aliases are fine
    nested = "[" * MAX_DEPTH + "]" * MAX_DEPTH
    assert json_loads(nested, "j") is not None and yaml_document(nested, "y")[0] is not None
    for deep in ("[" * (MAX_DEPTH + 1) + "]" * (MAX_DEPTH + 1), "[" * 100_000 + "]" * 100_000):
        with pytest.raises(InputError, match="nested deeper than"):
            json_loads(deep, "j")
        with pytest.raises(InputError, match="nested deeper than"):
            yaml_document(deep, "y")


def test_shown_bounds_what_messages_print():
    from deixis.errors import shown

    assert shown(list(range(10**6))) == "list of 1000000 items"
    assert len(shown("x" * 10**6)) <= 80 and "\n" not in shown("a\nb")
