"""What a user does with the models: identify a robot from lab readings (:mod:`.identify`),
calibrate its contact (:mod:`.calibrate`), validate against the thesis's runs (:mod:`.validate`),
predict the measured runs (:mod:`.predict`), compare with MuJoCo (:mod:`.compare`) and sweep
parameter grids (:mod:`.sweep`). Drive logs and closed-loop control have their own packages,
:mod:`skidsteer.logs` and :mod:`skidsteer.control`."""
