"""vsensor.cosim.scenarios: what the Driver FMU drives.

- :mod:`.spec`: the Scenario specification and its tables (controls, path, road), as the Driver reads them.
- :mod:`.manoeuvres`: the manoeuvre library, one function per manoeuvre returning a Scenario.
- :mod:`.roads`: road profiles (ISO 8608 random roads, 1-cos bumps) for a scenario's road table.
- :mod:`.path_planning`: the reference path through the coned lanes of the ISO 3888-2 lane change.
- :mod:`.catalog`: the named scenarios of ``vsensor run``: how each is built from the run options
  and which metrics judge it.
"""
