"""The batched 2D world: geometry, walls and maps, LiDAR, Social-Force pedestrians, collisions and the
simulator that steps them (every state tensor [B, ...])."""
