robot: {sensor_to_robot: &a [*a, *a]}
