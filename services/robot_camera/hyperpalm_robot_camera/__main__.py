from hyperpalm_robot_camera.service import main

main()
