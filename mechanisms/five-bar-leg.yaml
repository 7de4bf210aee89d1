name: five-bar-leg
description: >-
  A Minitaur/Doggo-style leg: a symmetric five-bar whose two upper links turn
  about one coaxial hip pin through the body (two motors on one axis), upper
  links 10 and lower links 20 (cm), the foot where the lower links meet.
  Drawn with the upper links 40 degrees either side of straight down.
units: cm
ground: body
output: lower_front

links:
  body: {}
  upper_front: {}
  upper_rear: {}
  lower_front: {}
  lower_rear: {}

joints:
  hip: {links: [body, upper_front, upper_rear], at: [0, 0]}
  knee_front: {links: [upper_front, lower_front], at: [6.427876096865393, -7.66044443118978]}
  knee_rear: {links: [upper_rear, lower_rear], at: [-6.427876096865393, -7.66044443118978]}
  ankle: {links: [lower_front, lower_rear], at: [0, -26.59935698928948]}

points:
  foot: {link: lower_front, at: [0, -26.59935698928948]}

actuators:
  hip: {range: [-80, 15]}       # the front upper link's angle
  hip#2: {range: [-195, -100]}  # the rear upper link's angle: the upper links never cross
