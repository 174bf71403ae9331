"""Scientific studies behind the Results page and the guides: the bath's frequency, the
four-gel field, the drift in a gradient, the homeostat, the SP gel's swelling, and the
light's calibration."""
