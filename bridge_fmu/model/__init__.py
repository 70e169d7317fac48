"""The FE model of a bridge: sparse M and K over the free DOFs, the load paths along the deck.

Every bridge type ends up as one :class:`~bridge_fmu.model.fe.FEModel`: the built-in
Euler-Bernoulli beam (``fe``), the grillage deck (``grillage``), or matrices imported from
other programs (``importers/``: Matrix Market, ANSYS, NASTRAN, OpenSees). ``paths`` maps the
DOFs to the deflection along a path (piecewise cubics), ``operators`` gives the sparse rows
behind a path's shape functions (the full-order and OpenSees routes load and read the DOF
vector through them). :func:`bridge_fmu.build.fe_model` picks the builder a spec needs.

May import: ``vbi_common``, ``bridge_fmu.spec`` (the validated keys), ``bridge_fmu.kernels``
(the path shapes, the OpenSees domain), numpy, scipy; openseespy and the optional readers
of the importers.
"""
