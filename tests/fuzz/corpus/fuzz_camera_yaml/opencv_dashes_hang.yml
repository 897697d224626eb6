%YAML:1.0
---@idage: 640
im--@ida ]
