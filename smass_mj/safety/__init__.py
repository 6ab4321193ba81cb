"""Safe navigation: the ship domain of the reports and the safety filter's models.

- :mod:`~smass_mj.safety.params`: the ship domain and the filter's parameters
  (``scenarios/data/safety.toml``);
- :mod:`~smass_mj.safety.hulls`: hull capsules and their distances;
- :mod:`~smass_mj.safety.domain`: the elliptical ship domain (Fujii & Tanaka 1971);
- :mod:`~smass_mj.safety.tracks`: own-ship track models (Nomoto + steering gear);
- :mod:`~smass_mj.safety.observed`: surfaces from the rangefinder, AIS-like tracks;
- :mod:`~smass_mj.safety.search`: the filter's search for the closest safe command.

The engine's stages use them: :mod:`smass_mj.stages.safety` (the metrics, every step)
and :mod:`smass_mj.stages.shield` (the filter, with ``shield=True``).
"""
