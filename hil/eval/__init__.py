"""Offline evaluation of vision_pc perception against the renderer's ground truth (issue #8 item 6)."""
