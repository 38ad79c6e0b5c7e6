"""What comes out for people and other tools: figures (:mod:`.plots`), the HTML report
(:mod:`.report`), runs to watch in Foxglove or rerun (:mod:`.watch`) and the robot as MJCF or
URDF (:mod:`.export`)."""
