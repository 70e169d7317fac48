"""What a ``[bridge]`` table may say, validated into frozen dataclasses.

:mod:`~bridge_fmu.spec.bridge` holds :class:`~bridge_fmu.spec.bridge.BridgeSpec` and
:func:`~bridge_fmu.spec.bridge.parse_bridge`, which checks the type and hands the table
to the parser of its type: ``beam``, ``grillage``, ``imported`` (``matrices``, ``ansys``,
``nastran``), ``opensees``; ``common`` checks the keys every type shares. Sub-tables and
key groups have their own modules: ``basis`` (``[bridge.component]``), ``spatial``
(torsion, axial DOFs, horizontal forces, reactions), ``full`` (``[bridge.full]``),
``opensees`` (``[bridge.opensees]``). ``properties`` and ``units`` are the light data types
the specs carry (supports, damping, unit systems).

Every problem is collected with its key path; file contents are checked when the model
is loaded (:mod:`bridge_fmu.model`), still before anything runs.

May import: ``vbi_common`` and its own modules; numpy (``properties``, ``units``), never
scipy: reading a scenario does not import it. Nothing else of ``bridge_fmu``.
"""
