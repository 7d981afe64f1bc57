"""OMMS with regrasps through table placements (fixed cable end)."""
