"""The co-simulation core: a scenario in, a result out.

- :mod:`.schema` reads a scenario (a file, YAML text or a mapping) with every problem located
  (:mod:`.reading` the bounded YAML reading), into a :mod:`.scenario`; :mod:`.units` turns its
  unit strings into SI numbers; :mod:`.catalog` reads the component types from the FMUs' model
  descriptions; :mod:`.system` resolves the scenario against them (:mod:`.wiring` its links
  and exchange stages), and ``System.with_parameters`` makes variants of it from data.
- :mod:`.master` sets the system up at the Courant step and steps it; :mod:`.exchange` is its
  exchange plan; :mod:`.backend` the contract of the two backends, :mod:`.fmu_backend` (the
  FMUs through FMPy) and :mod:`.inprocess` (the same models without FMI).
- :mod:`.runner` does all of that in one call; :mod:`.recording` and :mod:`.results` write what
  a run recorded; :mod:`.output` claims result folders; :mod:`.errors` the two kinds of error;
  :mod:`.progress`, :mod:`.interrupt` and :mod:`.parallel` (Dask) serve the long work.
"""
