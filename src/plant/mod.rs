//! Knuckle-cylinder plant (shared/design/plant-model.md).
