"""Sensing: the LV-MaxSonar-EZ4 beam, nearest echoes, noise and the three mounts."""
