"""The co-simulation master, one job per module (the entry points are in :mod:`.engine`).

Before any FMU runs — everything here is plain data, every problem exit 2:

- :mod:`.locate` — each component's FMU file (built from ``components/`` when stale) and model description;
- :mod:`.fmu` — one FMU over fmpy: its description (variables, units, dependencies), a running instance;
- :mod:`.graph` — connections resolved (types, unit factors), algebraic loops, stepping order, the plan;
- :mod:`.binding` — a scenario bound to its descriptions: the :class:`~.binding.BoundSystem`;
- :mod:`.algorithms` — the coupling algorithms (registry; one module each) and their plan semantics.

Running it:

- :mod:`.engine` — :func:`~.engine.bind_scenario`, :func:`~.engine.run_bound`, the :class:`~.engine.Run`;
- :mod:`.execution` — instances initialised and stepped, observers and manipulators called when due;
- :mod:`.layout` — the loop's flat list of values, each FMU's slices and ports;
- :mod:`.observers` — results (``results.csv`` via :mod:`.recorder`), checks, progress, the status file;
- :mod:`.manipulators` — timed events (set, bias) at communication points;
- :mod:`.failure` — exceptions, signals and watchdog timeouts become the summary and the exit code;
- :mod:`.summary` — ``summary.json``; :mod:`.guards` — timeouts and Discard retries;
  :mod:`.worker` — isolated FMU processes.
"""
