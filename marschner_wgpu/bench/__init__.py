"""Benchmarks: ``marschner-wgpu bench KIND`` (``cli/bench.py`` maps each KIND to
``marschner_wgpu.bench.<kind>:run_bench_<kind>``). Each prints Markdown tables (or JSON rows);
timings are warm medians of wall clock to a blocking readback, to be compared as ratios within
one run.

- :mod:`.bake` — GPU LUT bake against the NumPy float64 bake, per LUT size, σ_a and TRT mode.
- :mod:`.render` — frame time per shading mode (flat, Kajiya–Kay, LUT, analytic) and rate.
- :mod:`.effects` — frame and bake time per effect plan (lobes, head, fillers, culling,
  shadows, transparency).
- :mod:`.shadows` — frame time of each shadow mode against none, by strand count.
- :mod:`.accuracy` — error against a converged Mitsuba reference, against time, for every knob
  of ours and for Mitsuba's samples per pixel (``accuracy_grid``: the rows as data;
  ``accuracy_reference``: the cached reference; ``accuracy_front``: fronts and the
  equal-error speed-up; ``docs/accuracy.md``).
- :mod:`.furnace` — the white-fibre furnace ρ(θ_i) per β_R, α_R and longitudinal mode, for
  the reference and (``--luts``) the baked LUTs (no timing: an energy table).
- :mod:`.common` — what they share: :func:`~.common.median_ms`, :func:`~.common.emit`,
  :func:`~.common.int_list`.
"""
