"""The ROS 2 node: conversion of messages and parameters, delegation to the engine."""
