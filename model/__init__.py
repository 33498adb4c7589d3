"""trispec.model: the physics of the thesis as pure, vectorised functions (SI units).

``contact`` (Hertz, App. E), ``film`` (Eq. 3.1-3.10, Roelands), ``asperity``
(Greenwood-Williamson, Eq. 3.11-3.14), ``mixed`` (load sharing, Stribeck and traction
curves, section 3.1), ``shear`` (Eyring), ``thermal`` (frictional heating, section
3.2), ``viscoelastic`` (Maxwell-Eyring, App. H/J), ``starvation``, ``lateral``,
``empirical`` (Eq. 5.2); ``layer`` (the COF of a BL / Eyring / Maxwell-Eyring layer on
a wheel-rail contact, chapter 6) and ``scaling`` (that layer on other wheels and at
other temperatures, sections 5.4 and 7.2); ``parameters`` (the thesis tables and the
TriSpec measuring wheel ``TRISPEC_WHEEL`` as named parameter sets); ``errors``.

This package imports only numpy, scipy and itself.
"""
