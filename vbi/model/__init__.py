"""The model: the paper's parameters and cases, the beam's symbolic derivation and its
Galerkin arrays (generated once by :mod:`vbi.model.codegen`), and seeded road profiles
(docs/MODEL.md sections 1-4 and 7)."""
