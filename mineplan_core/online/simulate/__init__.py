"""The shift simulator: what the railway does with a published plan and the disturbances."""
