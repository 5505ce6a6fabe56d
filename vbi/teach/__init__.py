"""What the notebooks teach with: the apps (widgets), the drawings of the system, the claims
that hold prose to numbers, the exercises and their checks, the student edition."""
