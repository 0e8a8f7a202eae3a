import os
from typing import Any, Callable, Dict, List, Mapping, Optional, Union

import pyarrow as pa

__version__: str

_Sweep = Union[str, os.PathLike[str], Mapping[str, Any]]
_Path = Union[str, os.PathLike[str]]

class SweepError(ValueError): ...
class ResultsError(Exception): ...
class EngineError(RuntimeError): ...
class ColumnError(ValueError): ...
class SweepWarning(UserWarning): ...

def run(
    sweep: _Sweep,
    *,
    engine: str = "auto",
    adapter: Optional[str] = None,
    threads: Optional[int] = None,
    shard: Optional[str] = None,
    out: Optional[_Path] = None,
    resume: bool = False,
    force: bool = False,
    allow_mixed: bool = False,
    progress: Union[None, bool, Callable[[int, int], Any]] = None,
    strict: bool = False,
) -> pa.Table: ...
def trace(
    sweep: _Sweep,
    row: int,
    *,
    every: int = 1,
    engine: str = "auto",
    adapter: Optional[str] = None,
    threads: Optional[int] = None,
    strict: bool = False,
) -> pa.Table: ...
def read(path: _Path) -> pa.Table: ...
def provenance(table: pa.Table) -> Dict[str, Any]: ...
def compare(
    path: _Path,
    *,
    between: str,
    metric: str = "sync_iae",
    paired_on: Optional[str] = None,
    higher_is_better: bool = False,
) -> Dict[str, Any]: ...
def optimize(
    sweep: _Sweep,
    *,
    out: _Path,
    engine: str = "auto",
    adapter: Optional[str] = None,
    threads: Optional[int] = None,
    resume: bool = False,
    force: bool = False,
    allow_mixed: bool = False,
    validate: Optional[int] = None,
    best: Optional[_Path] = None,
    best_draws: str = "search",
    strict: bool = False,
) -> Dict[str, Any]: ...
def keys() -> List[Dict[str, Any]]: ...
def devices() -> Dict[str, Any]: ...
def check(seed: Optional[int] = None, adapter: Optional[str] = None) -> Dict[str, Any]: ...
