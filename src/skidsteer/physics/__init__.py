"""The physics: rotations (:mod:`.frames`), friction laws (:mod:`.friction`), normal loads
(:mod:`.loads`), the ground (:mod:`.terrain`), contact mechanics shared by the models
(:mod:`.contact`) and the drive laws (:mod:`.drive`). Plain functions of SI quantities; they know
no model, backend or workflow (docs/architecture.md)."""
