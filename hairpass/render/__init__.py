"""The pass renderer (thesis ch. 6): hair as camera-facing ribbons, Kajiya-Kay, skin holdout, float EXR."""
