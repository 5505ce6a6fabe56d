"""Planar vehicles from descriptions (``data/vehicles/*.toml``): the description and the
library (:mod:`~vbi.vehicles.description`) and the equations SymPy derives from their
energies (:mod:`~vbi.vehicles.derivation`; docs/MODEL.md section 3.4)."""

from vbi.vehicles.derivation import (
    SymbolicVehicle,
    VehicleEquations,
    derive,
    derive_numbers,
    derive_parametric,
    derive_symbolic,
    fingerprint,
    structure,
)
from vbi.vehicles.description import (
    PART_FIELDS,
    Body,
    Group,
    Hitch,
    Tyre,
    Vehicle,
    alias_entries,
    from_dict,
    list_vehicles,
    load_vehicle,
    read_vehicle,
    validate,
    vehicles_dir,
    with_value,
)

__all__ = [
    "PART_FIELDS", "Body", "Group", "Hitch", "SymbolicVehicle", "Tyre", "Vehicle",
    "VehicleEquations", "alias_entries", "derive", "derive_numbers", "derive_parametric",
    "derive_symbolic", "fingerprint", "from_dict", "list_vehicles", "load_vehicle",
    "read_vehicle", "structure", "validate", "vehicles_dir", "with_value",
]
