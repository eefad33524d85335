"""The wire protocol between the vehicle's Arduino firmware and the Raspberry Pi controller."""
