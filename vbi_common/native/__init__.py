"""Native (C) FMUs: the FMI 2.0 co-simulation wrapper in ``fmi2/``, the data readers'
shared code in ``data/``, and their build.

- ``fmi2/``: the one model-independent FMI 2.0 co-simulation wrapper in C
  (``fmi2Functions.c``, ``vbi_instance.c``, ``vbi_fmustate.c``); a model plugs in through
  the API of ``fmi2/vbi_model.h``;
- ``data/``: compiled into every FMU with the wrapper: ``vbi_resource.c`` reads a model
  data file from the FMU's ``resources/``, ``vbi_bytes.h`` reads its little-endian fields
  (the bridge's and the vehicle's readers use both);
- :mod:`.build_native`: compiles a model folder (``native.json`` + its C files) with the
  wrapper into ``<folder>/_build/<platform>/<ModelIdentifier>.so``; ``setup.py`` runs it
  at install time, the FMU builders when a library is missing or older than its sources.

May import: the standard library only (``setup.py`` loads :mod:`.build_native` by path).
"""
