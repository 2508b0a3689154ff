"""harness.camera"""
