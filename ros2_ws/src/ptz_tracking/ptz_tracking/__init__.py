"""Kalman multi-target tracker fusing PTZ camera detections and GPS."""
