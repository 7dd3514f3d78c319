"""gran-node in Python: recordings and analysis results as numpy arrays and DataFrames.

- :func:`open` reads a recording (``.mcap``): its runs, each copy of a run, and for one
  copy its snapshots, reduced snapshots, collision records, status and run end, streamed
  message by message.
- :func:`results` reads what ``gran-node analyze`` wrote: the tables as pandas
  DataFrames and ``summary.json`` with values and errors.
- :func:`subscribe` yields the live bus's messages, decoded the same way.
- :mod:`gran_node.wire` decodes one wire message (by wire format version); every size in
  a message is checked before it sizes an array, and a malformed message raises
  :class:`WireError` naming it.
"""

from .live import subscribe
from .recording import Copy, Recording, Run, open
from .results import Group, Results, Summary, results
from . import dump
from .wire import WireError, decode

__all__ = ["Copy", "Group", "Recording", "Results", "Run", "Summary", "WireError", "decode",
           "open", "results", "subscribe"]
