"""The suite's one root error class.

Every error a user's input or environment causes (a bad value, a missing file, an engine that
is not installed) is an :class:`HHDError` with a one-line message that names the value and the
fix. The commands catch :class:`HHDError` (one stderr line, exit 2); any other exception is a
bug and keeps its traceback.

This module imports nothing from the suite, so every layer (``scenes``, ``engines``,
``calibration``, ``compare`` and the front door) can import it without a cycle. The layers'
own classes keep their names and their builtin bases, so ``except ValueError`` code still works:

=========================  ==============================================  =====================
class                      where                                           also a
=========================  ==============================================  =====================
``SceneError``             ``scenes.scene`` (``ImplausibleHeightError``,   ``ValueError``
                           ``calibration.protocols.ProtocolError``)
``EngineError``            ``engines.base`` (``TimestepTooCoarseError``,   ``RuntimeError``
                           ``NotSupported``, ``EngineUnavailable``)
``CheckError``             ``engines.user_model``                          ``ValueError``
``ParamsFileError``        ``calibration.params_file``                     ``ValueError``
``OutputNotWritable``      ``hertz_head_drop.io``                          ``OSError``
=========================  ==============================================  =====================
"""
from __future__ import annotations


class HHDError(Exception):
    """A bad input or a missing optional part, with a one-line message naming the value and the fix."""


__all__ = ["HHDError"]
