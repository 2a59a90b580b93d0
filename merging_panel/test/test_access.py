import pytest
from merging_panel.access import MIN_TOKEN_LENGTH, Access


def test_without_a_token_file_everyone_commands():
    assert Access.from_file(None).may_command(None)


def test_with_a_token_only_that_token_commands(tmp_path):
    token = "s3cret-token-0123456789"
    path = tmp_path / "token"
    path.write_text(token + "\n")
    access = Access.from_file(path)
    assert access.may_command(token) and access.role(token) == "operator"
    for presented in (None, "", token[:-1], token + "x"):
        assert not access.may_command(presented) and access.role(presented) == "viewer"


def test_a_short_token_is_refused_with_its_length(tmp_path):
    path = tmp_path / "token"
    path.write_text("short")
    with pytest.raises(ValueError, match=f"5 characters, at least {MIN_TOKEN_LENGTH}"):
        Access.from_file(path)
