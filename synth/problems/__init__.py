"""Problem files: declarations (options, ``[thesis]`` keys) and loading.

* :mod:`.options` -- every ``[synthesis]`` option as a typed
  :class:`~synth.problems.options.Option` (``OPTIONS[kind]``,
  :func:`~synth.problems.options.options_table`);
* :mod:`.thesis` -- the allowed ``[thesis]`` keys;
* :mod:`.loader` -- :func:`load_problem`, :func:`load_problems`,
  :func:`problem_from_dict`, :func:`with_options`, :class:`Problem`.

Nothing here imports :mod:`synth.design`; :func:`runner_for` imports a
chapter runner only when a problem is solved.
"""

from .loader import Problem as Problem
from .loader import RunnerUnavailableError as RunnerUnavailableError
from .loader import load_problem as load_problem
from .loader import load_problems as load_problems
from .loader import problem_from_dict as problem_from_dict
from .loader import runner_for as runner_for
from .loader import with_options as with_options
from .options import OPTIONS as OPTIONS
from .options import Option as Option
from .options import options_table as options_table

__all__ = ["Option", "OPTIONS", "Problem", "RunnerUnavailableError", "load_problem", "load_problems",
           "options_table", "problem_from_dict", "runner_for", "with_options"]
