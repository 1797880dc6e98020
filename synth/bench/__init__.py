"""Benchmarks: each module ``synth/bench/<piece>.py`` defines
``run(repeats=...) -> list[dict]`` (optionally also a ``quick`` keyword);
``synth bench`` (:mod:`synth.bench.runner`) runs every piece it finds in one
process, side by side, and writes ``reports/bench.md`` and ``bench.json``
with the machine noted.  Benchmarks measure; tests check.
"""
