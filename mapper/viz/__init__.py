"""Pictures of results for people: contact sheets and plan drawings (PNG, via OpenCV)."""
