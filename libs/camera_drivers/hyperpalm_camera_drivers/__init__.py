"""Camera drivers shared by the hand camera (operator) and the robot camera (robot).

Only what both sides need: the driver interface, the RealSense and USB-webcam drivers, the
grab thread, and fitting an image into the stream's size. OpenCV is an extra (``webcam``)
that the USB webcam and fitting need; the RealSense path does not.
"""
