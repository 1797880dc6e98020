"""Results and the comparison report: results.json (+ schema), sections, reports/README.md.

Chapter sections live in :mod:`synth.report.ch2` / :mod:`synth.report.ch3`
(``render(result, outdir) -> (markdown, figures)``); this package assembles
them.  It reads only certified results.
"""

from .markdown import assemble as assemble
from .markdown import write_report as write_report
from .results import ResultsSchemaError as ResultsSchemaError
from .results import build_results as build_results
from .results import example_entry as example_entry
from .results import machine_info as machine_info
from .results import merge_results as merge_results
from .results import read_results as read_results
from .results import to_jsonable as to_jsonable
from .results import validate_results as validate_results
from .results import write_results as write_results

__all__ = [
    "assemble", "write_report", "ResultsSchemaError", "build_results", "example_entry", "machine_info",
    "merge_results", "read_results", "to_jsonable", "validate_results", "write_results",
]
