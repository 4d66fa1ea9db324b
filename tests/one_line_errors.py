"""The assertion the hostile-input batteries share: a bad input gets one clear line."""

from __future__ import annotations

import warnings

import pytest


def raises_one_line(call, fragment, error=ValueError):
    """``call()`` raises ``error`` whose one-line message contains ``fragment``."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(error) as info:
            call()
    message = str(info.value)
    assert fragment in message, message
    assert "\n" not in message.strip(), message
    return message


def cli_fails_in_one_line(capsys, argv, *fragments):
    """``nanoindent argv`` exits 2 with one stderr line holding every fragment."""
    from nanoindent_ase.cli import main

    assert main([str(a) for a in argv]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for fragment in fragments:
        assert str(fragment) in lines[0], (fragment, lines[0])
    return lines[0]
