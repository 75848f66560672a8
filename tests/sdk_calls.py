"""Plain-SDK calls to an emulated bus served by another process, on a busy machine."""

from __future__ import annotations

import dynamixel_sdk as sdk


def answered(ask, attempts: int = 5):
    """``ask()`` (an SDK call returning a tuple whose result code is its 2nd item, or an int
    result code) asked again while it times out: on a busy machine the server can be held
    past the plain SDK's 34 ms, and biped's bus retries too.  What it answered at last."""
    for _ in range(attempts):
        answer = ask()
        code = answer if isinstance(answer, int) else answer[1]
        if code != sdk.COMM_RX_TIMEOUT:
            break
    return answer
