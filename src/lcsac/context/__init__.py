"""The context: its encoder, the context in hand while acting, its objectives, the refresh, the probe."""
