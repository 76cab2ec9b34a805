%YAML 1.2
---
format: floorbot-camera/1
name: floorbot wide-angle camera
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 320., 0., 319.5, 0., 320., 239.5, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.28000000000000003, 0.080000000000000002, 0., 0., 0. ]
pan_axis_x_m: 0.10000000000000001
pan_axis_y_m: 0.
forward_offset_m: 0.02
height_m: 0.14000000000000001
tilt_rad: 0.43633231299858238
roll_rad: 0.
servo_centre_deg: 115.
servo_gain: 1.
servo_sign: 1
image_to_floor_homography: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1.0496317496920201e-19, -0.00060606988058756314,
       -0.54940915597936291, 0.0017110130441688434, 0.,
       -0.54666866761194566, -2.9956046577706185e-19,
       -0.011076460326082185, 1. ]
