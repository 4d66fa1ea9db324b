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
