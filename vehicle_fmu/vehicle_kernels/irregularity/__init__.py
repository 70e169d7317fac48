"""Track and road irregularity r(s): spectra, random harmonics, shapes, the profile of each contact.

``spectra`` (PSDs as data), ``harmonics`` (the seeded generator, the reference of the
native runtime's), ``profiles`` (deterministic shapes, tabulated data, sums, tyre-patch
averages) and ``build`` (a scenario's components -> the profile each contact sees).

May import: numpy and its own modules (it runs inside the FMU).
"""
