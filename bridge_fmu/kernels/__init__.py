"""What runs every step inside the pythonfmu bridge FMUs: pure functions over arrays.

One package per route, each copied into its FMUs under the bare name its slave imports:
``modal`` as ``bridge_kernels`` (exact modal step, path shapes, contact compliance),
``full`` as ``full_kernels`` (Newmark / generalized-alpha steps, loads and responses at
moving points; the OpenSees route uses them too), ``opensees`` as ``opensees_kernels``
(the one OpenSees domain of a process, stepping over an exchange interval). They know
nothing of FMI and import only numpy, scipy or openseespy and their own modules. The
build also uses them (the modal path shapes, the OpenSees domain), which is why they sit
below ``model`` and ``reduction`` rather than inside ``routes``.

May import: numpy, scipy, openseespy and each package its own modules only (they run
inside the FMU).
"""
