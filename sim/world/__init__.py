"""The world: MuJoCo's scene (``scene``), the plant that owns the truth (``plant``), the car's equations of motion
(``car_motion``), the air, the noise processes, the loop's timing, the flight limits and the vehicles' sizes."""
